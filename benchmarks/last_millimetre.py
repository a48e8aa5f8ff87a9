"""Can a network see the last millimetre? Offline: from the start `typist calibrate` gives, how well does
Table 2's network, on a fingertip view, say the move that puts each fingertip on its key's centre?

    python benchmarks/last_millimetre.py --scenes 5000 5200 --views 50
    python benchmarks/last_millimetre.py --scenes 5000 5200 --views 50 --observation fovea
    python benchmarks/last_millimetre.py --press-at-once     # the bar: press where the closed loop starts

Each scene (`ReferenceKeysEnv`, `start="calibrated"`, randomised) gives its start and `--views`
states with both fingertips displaced up to 4 mm (`views_around_start`), each labelled with the true
offset (`teacher_state`, the simulator's truth: labels only). The first fifth of the scenes is held
out. The network (16 channels, one 256-unit hidden layer, as `fovea-cal`'s student) learns the move
(the offset's negative, at most 2 mm an axis, as the teacher says it) by squared error; printed: the
mean distance between the move it says and the true one on the held-out scenes, beside saying "no
move", every 1000 mini-batches; and what the starts themselves are off by (their mean and spread).
`--press-at-once`: instead, the bar a learned policy must clear: `typist train`'s held-out evaluation
(its 56 randomised scenes, `fovea-cal`'s configuration) of pressing at once where the closed loop starts.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def gather(seeds: list[int], views: int, observation: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    import torch
    torch.set_num_threads(1)
    from typist.learning.env import ReferenceKeysEnv
    env = ReferenceKeysEnv(start="calibrated", randomize=True, observation=observation)
    rng = np.random.default_rng(seeds[0])
    xs, labels, scene = [], [], []
    try:
        for seed in seeds:
            obs, info = env.reset(seed=seed)
            for o, state in [(obs, info["teacher_state"]), *env.views_around_start(views, 4.0, rng)]:
                xs.append(np.round(o * 255).astype(np.uint8))
                labels.append(state)
                scene.append(seed)
    finally:
        env.close()
    return np.array(xs), np.array(labels), np.array(scene)


def learn(x, labels, scene, updates: int, shift: int, seed: int = 0) -> list[dict]:
    import torch

    from typist.learning.ddpg import random_shift
    from typist.learning.networks import Actor, to_batch
    torch.set_num_threads(2)
    torch.manual_seed(seed)
    x = torch.as_tensor(x)
    offset_mm = torch.as_tensor(labels).view(-1, 2, 3)[..., :2] * 10.0     # action axes
    want = -offset_mm.clamp(-2.0, 2.0)
    held = set(np.unique(scene)[: max(1, len(np.unique(scene)) // 5)])
    test = torch.as_tensor(np.array([s in held for s in scene]))
    train_i, test_i = torch.nonzero(~test)[:, 0], torch.nonzero(test)[:, 0]
    net = Actor(16, 2, 256)
    opt = torch.optim.AdamW(net.parameters(), lr=1e-3, weight_decay=1e-4)
    gen = torch.Generator().manual_seed(seed)
    rows = []
    for it in range(1, updates + 1):
        idx = train_i[torch.randint(0, len(train_i), (64,), generator=gen)]
        batch = to_batch(x[idx].float() / 255, 2)
        if shift:
            batch = random_shift(batch, shift, gen)
        loss = ((net(batch).view(-1, 2, 3)[..., :2] * 2.0 - want[idx]) ** 2).sum(-1).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if it % 1000 == 0 or it == updates:
            net.eval()
            with torch.no_grad():
                said = torch.cat([net(to_batch(x[test_i[i:i + 512]].float() / 255, 2)).view(-1, 2, 3)[..., :2] * 2.0
                                  for i in range(0, len(test_i), 512)])
            net.train()
            true = want[test_i]
            inside = (true.abs() < 2.0).all(-1)         # moves the 2 mm step can say exactly
            rows.append({"updates": it, "train_loss_mm2": round(loss.item(), 3),
                         "held_out_error_mm": round(float((said - true).norm(dim=-1)[inside].mean()), 3),
                         "no_move_error_mm": round(float(true.norm(dim=-1)[inside].mean()), 3)})
            print(rows[-1], flush=True)
    return rows


class PressAtOnce:
    """Both arms press at their start: what `hddpg` and `scripted` do from the closed-loop start."""

    def act(self, obs, explore: bool) -> np.ndarray:
        return np.array([0, 0, 1, 0, 0, 1], np.float32)


def press_at_once() -> dict:
    import torch
    torch.set_num_threads(1)
    from typist.learning.config import load_config
    from typist.learning.train import evaluate, make_env
    cfg = load_config("fovea-cal")
    env = make_env(cfg)
    try:
        return evaluate(env, PressAtOnce(), cfg["eval_per_keyboard"])
    finally:
        env.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs=2, type=int, default=[5000, 5200], metavar=("FIRST", "END"))
    ap.add_argument("--views", type=int, default=50)
    ap.add_argument("--observation", default="fovea-fine", choices=["fovea-fine", "fovea"])
    ap.add_argument("--updates", type=int, default=4000)
    ap.add_argument("--shift", type=int, default=0, help="DrQ's random shift in pixels (0: none)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--press-at-once", action="store_true", help="only the bar: press where the closed loop starts")
    ap.add_argument("--out", help="write the figures as JSON")
    args = ap.parse_args()
    start = time.perf_counter()
    if args.press_at_once:
        result = press_at_once()
        print(f"pressing where the closed loop starts: {result['success_rate']:.1%} success, "
              f"{result['mean_error_mm']:.2f} mm ({time.perf_counter() - start:.0f} s)")
        if args.out:
            with open(args.out, "w") as f:
                json.dump(result, f, indent=1)
        return
    seeds = list(range(*args.scenes))
    chunks = [seeds[i::args.jobs] for i in range(args.jobs) if seeds[i::args.jobs]]
    with ProcessPoolExecutor(len(chunks), mp_context=multiprocessing.get_context("spawn")) as pool:
        parts = list(pool.map(gather, chunks, [args.views] * len(chunks), [args.observation] * len(chunks)))
    x, labels, scene = (np.concatenate([p[i] for p in parts]) for i in range(3))
    first = np.r_[True, scene[1:] != scene[:-1]]
    starts = labels[first].reshape(-1, 2, 3)[..., :2] * 10.0
    spread = starts.reshape(-1, 2).std(0)
    print(f"{len(x)} states from {first.sum()} scenes ({time.perf_counter() - start:.0f} s); the starts are "
          f"{np.linalg.norm(starts, axis=-1).mean():.3f} mm off (to the robot's right / away from it: mean "
          f"{[round(float(v), 2) for v in starts.reshape(-1, 2).mean(0)]} mm, spread "
          f"{[round(float(v), 2) for v in spread]} mm)", flush=True)
    rows = learn(x, labels, scene, args.updates, args.shift)
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"args": vars(args), "states": len(x), "rows": rows,
                       "start_error_mm": float(np.linalg.norm(starts, axis=-1).mean())}, f, indent=1)


if __name__ == "__main__":
    main()
