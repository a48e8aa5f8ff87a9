"""Steps per second of `typist/ReferenceKeys-v0`, rendering every step (what training pays).

Rows, each in a fresh process: each observation kind with a random policy and with the true-key
policy in one environment (torch on one thread: one core); a gymnasium AsyncVectorEnv of N processes
with random actions; and `BatchedReferenceKeys` (N environments in one process, the detector and the
CAE run once per step on all N frames) with each policy. Before timing, every environment has built
its scene for every keyboard (the first reset on a keyboard builds its world). Seeds are fixed; the
figures are wall-clock on this machine.

`--baseline REV` also runs every row with typist as it was at git revision REV (a temporary worktree),
each baseline row just before the same row now, so both see the machine alike; rows a revision
cannot run (no batched environment before it existed) are left out for it.

    python benchmarks/env_speed.py --steps 600 --envs 2 --baseline 48b8e33 --out env_speed.json
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from revision import revision_tree

KEYBOARDS = ["A", "B", "C", "D", "E", "laptop-a", "laptop-b"]


def _make(observation: str):
    def make():
        import torch
        torch.set_num_threads(1)
        from typist.learning.env import ReferenceKeysEnv
        return ReferenceKeysEnv(observation=observation, randomize=True)
    return make


def _warm(env) -> None:
    """Every keyboard's scene built (what the first reset on a keyboard costs is not a step's)."""
    for kb in KEYBOARDS:
        env.reset(seed=0, options={"keyboard": kb})


def single(observation: str, policy: str, steps: int, seed: int) -> dict:
    from typist.learning.reference_policies import TrueKeyPolicy, random_policy
    env = _make(observation)()
    _warm(env)
    rng = np.random.default_rng(seed)
    act = TrueKeyPolicy(env) if policy == "true-key" else (lambda: random_policy(env, rng))
    env.reset(seed=seed)
    episodes, start = 0, time.perf_counter()
    for i in range(steps):
        _, _, term, trunc, info = env.step(act())
        if term or trunc:
            episodes += 1
            env.reset(seed=seed + i + 1)
    seconds = time.perf_counter() - start
    env.close()
    return {"observation": observation, "policy": policy, "env": "one", "processes": 1, "steps": steps,
            "episodes": episodes, "seconds": round(seconds, 2), "steps_per_s": round(steps / seconds, 1),
            "steps_per_s_per_core": round(steps / seconds, 1)}


def vector(observation: str, steps: int, n: int, seed: int) -> dict:
    import gymnasium as gym
    envs = gym.vector.AsyncVectorEnv([_make(observation) for _ in range(n)])
    _warm(envs)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.uniform(low, high, (n, 6)).astype(np.float32))
    seconds = time.perf_counter() - start
    envs.close()
    cores = min(n, os.cpu_count() or 1)
    return {"observation": observation, "policy": "random", "env": "async", "processes": n, "steps": steps * n,
            "seconds": round(seconds, 2), "steps_per_s": round(steps * n / seconds, 1),
            "steps_per_s_per_core": round(steps * n / seconds / cores, 1)}


def batched(observation: str, policy: str, steps: int, n: int, seed: int) -> dict:
    import torch
    torch.set_num_threads(1)
    from typist.learning.batched_env import BatchedReferenceKeys
    from typist.learning.reference_policies import TrueKeyPolicy
    envs = BatchedReferenceKeys(n, observation=observation, randomize=True)
    _warm(envs)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    policies = [TrueKeyPolicy(env) for env in envs.envs]
    low, high = envs.single_action_space.low, envs.single_action_space.high
    done, episodes = 0, 0
    start = time.perf_counter()
    while done < steps:
        # Steps that apply an action; a step that resets an ended environment (gymnasium's next-step
        # autoreset) is timed but not counted, as the single rows time their resets between steps.
        done += int((~envs.resetting).sum())
        actions = np.stack([p() for p in policies]) if policy == "true-key" else \
            rng.uniform(low, high, (n, 6)).astype(np.float32)
        _, _, term, trunc, _ = envs.step(actions)
        episodes += int((term | trunc).sum())
    seconds = time.perf_counter() - start
    envs.close()
    return {"observation": observation, "policy": policy, "env": f"batched {n}", "processes": 1,
            "steps": done, "episodes": episodes, "seconds": round(seconds, 2),
            "steps_per_s": round(done / seconds, 1), "steps_per_s_per_core": round(done / seconds, 1)}


def components(n: int, seed: int) -> dict:
    """Milliseconds per call of each part of an hddpg step, in one process (one torch thread)."""
    import torch
    torch.set_num_threads(1)
    from typist.learning.env import ReferenceKeysEnv
    from typist.perception.frames import learning_frame
    env = ReferenceKeysEnv(observation="hddpg", randomize=True)
    env.reset(seed=seed)
    d = env.driver
    frame = learning_frame(d)
    frames = np.stack([frame] * 4)
    q = env._q
    parts = {
        "render (136x80)": lambda: learning_frame(d),
        "detector": lambda: env.detector(frame),
        "detector, batch of 4 (per frame)": lambda: env.detector.predict_batch(frames),
        "CAE encoder": lambda: env.encoder(frame),
        "CAE encoder, batch of 4 (per frame)": lambda: env.encoder.encode_batch(frames),
        "IK for a 2 mm step": lambda: d.ik.solve_or_raise(env._tips, q),
        "jump_to (checked)": lambda: d.jump_to(q),
        "whole observation": lambda: env._observe(),
    }
    out = {}
    for name, fn in parts.items():
        fn()
        per = 4 if "batch of 4" in name else 1
        start = time.perf_counter()
        for _ in range(n):
            fn()
        out[name] = round((time.perf_counter() - start) / n / per * 1000, 3)
    env.close()
    return out


def measure(spec: dict) -> dict:
    kind = spec["env"]
    if kind == "one":
        return single(spec["observation"], spec["policy"], spec["steps"], spec["seed"])
    if kind == "async":
        return vector(spec["observation"], spec["steps"], spec["n"], spec["seed"])
    return batched(spec["observation"], spec["policy"], spec["steps"], spec["n"], spec["seed"])


def run_row(spec: dict, tree: Path | None = None) -> dict | None:
    """One row in a fresh process, with this checkout's typist or (with `tree`) another revision's."""
    env = {**os.environ, "PYTHONPATH": str(tree or Path(__file__).resolve().parents[1])}
    out = subprocess.run([sys.executable, __file__, "--row", json.dumps(spec)], env=env, capture_output=True,
                         text=True)
    if out.returncode != 0:
        if tree is not None:
            return None         # this revision cannot run the row
        raise SystemExit(f"row {spec} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--envs", type=int, default=2)
    ap.add_argument("--batch", type=int, default=4, help="environments of the batched rows")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--baseline", metavar="REV", help="also run every row at this git revision, side by side")
    ap.add_argument("--out", default=None)
    ap.add_argument("--row", help=argparse.SUPPRESS)        # internal: one row's spec (JSON); prints its result
    args = ap.parse_args()
    if args.row:
        print(json.dumps(measure(json.loads(args.row))))
        return
    common = {"steps": args.steps, "seed": args.seed}
    specs = []
    for obs in ("hddpg", "pixels"):
        specs += [{"env": "one", "observation": obs, "policy": p, **common} for p in ("random", "true-key")]
        specs.append({"env": "async", "observation": obs, "policy": "random", "n": args.envs, **common})
    specs += [{"env": "batched", "observation": "hddpg", "policy": p, "n": args.batch, **common}
              for p in ("random", "true-key")]
    rows, before = [], []
    with revision_tree(args.baseline) if args.baseline else contextlib.nullcontext() as tree:
        for spec in specs:
            if tree is not None:
                before.append(run_row(spec, tree))
                print("before", before[-1], flush=True)
            rows.append(run_row(spec))
            print("now   ", rows[-1], flush=True)
    head = f"{'observation':<12}{'policy':<10}{'env':<11}{'procs':>6}{'steps':>7}"
    print(f"\n{head}{'steps/s':>10}{'per core':>10}" + (f"{'before':>10}{'ratio':>7}" if args.baseline else ""))
    for i, r in enumerate(rows):
        line = (f"{r['observation']:<12}{r['policy']:<10}{r['env']:<11}{r['processes']:>6}{r['steps']:>7}"
                f"{r['steps_per_s']:>10}{r['steps_per_s_per_core']:>10}")
        if args.baseline:
            b = before[i]
            line += (f"{b['steps_per_s_per_core']:>10}{r['steps_per_s_per_core'] / b['steps_per_s_per_core']:>7.2f}"
                     if b else f"{'-':>10}{'-':>7}")
        print(line)
    parts = components(200, args.seed)
    print("\nms per call (one process, one thread):")
    for name, ms in parts.items():
        print(f"  {name:<38}{ms:>8.2f}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rows": rows, "baseline": before, "baseline_rev": args.baseline, "components_ms": parts,
                       "seed": args.seed, "cpus": os.cpu_count()}, f, indent=1)


if __name__ == "__main__":
    main()
