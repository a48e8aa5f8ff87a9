"""Steps per second of `typist/ReferenceKeys-v0`, rendering every step (what training pays).

Side by side in one run: each observation kind with a random policy and with the true-key policy in
one process (torch on one thread: one core), then a gymnasium AsyncVectorEnv of N processes with
random actions. Seeds are fixed; the figures are wall-clock on this machine.

    python benchmarks/env_speed.py --steps 600 --envs 2 --out env_speed.json
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def _make(observation: str):
    def make():
        import torch
        torch.set_num_threads(1)
        from typist.learning.env import ReferenceKeysEnv
        return ReferenceKeysEnv(observation=observation, randomize=True)
    return make


def single(observation: str, policy: str, steps: int, seed: int) -> dict:
    from typist.learning.reference_policies import TrueKeyPolicy, random_policy
    env = _make(observation)()
    rng = np.random.default_rng(seed)
    act = TrueKeyPolicy(env) if policy == "true-key" else (lambda: random_policy(env, rng))
    env.reset(seed=seed)
    episodes, presses, start = 0, 0, time.perf_counter()
    for i in range(steps):
        _, _, term, trunc, info = env.step(act())
        if term or trunc:
            episodes += 1
            presses += sum(v is not None for v in info["pressed"].values())
            env.reset(seed=seed + i + 1)
    seconds = time.perf_counter() - start
    env.close()
    return {"observation": observation, "policy": policy, "processes": 1, "steps": steps,
            "episodes": episodes, "seconds": round(seconds, 2), "steps_per_s": round(steps / seconds, 1),
            "steps_per_s_per_core": round(steps / seconds, 1)}


def vector(observation: str, steps: int, n: int, seed: int) -> dict:
    import gymnasium as gym
    envs = gym.vector.AsyncVectorEnv([_make(observation) for _ in range(n)])
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.uniform(low, high, (n, 6)).astype(np.float32))
    seconds = time.perf_counter() - start
    envs.close()
    cores = min(n, os.cpu_count() or 1)
    return {"observation": observation, "policy": "random", "processes": n, "steps": steps * n,
            "seconds": round(seconds, 2), "steps_per_s": round(steps * n / seconds, 1),
            "steps_per_s_per_core": round(steps * n / seconds / cores, 1)}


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
    q = env._q
    parts = {
        "render (136x80)": lambda: learning_frame(d),
        "detector": lambda: env.detector(frame),
        "CAE encoder": lambda: env.encoder(frame),
        "IK for a 2 mm step": lambda: d.ik.solve_or_raise(env._tips, q),
        "jump_to (checked)": lambda: d.jump_to(q),
        "whole observation": lambda: env._observe(),
    }
    out = {}
    for name, fn in parts.items():
        fn()
        start = time.perf_counter()
        for _ in range(n):
            fn()
        out[name] = round((time.perf_counter() - start) / n * 1000, 3)
    env.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--envs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rows = []
    for obs in ("hddpg", "pixels"):
        for policy in ("random", "true-key"):
            rows.append(single(obs, policy, args.steps, args.seed))
            print(rows[-1], flush=True)
        rows.append(vector(obs, args.steps, args.envs, args.seed))
        print(rows[-1], flush=True)
    print(f"\n{'observation':<12}{'policy':<10}{'procs':>6}{'steps':>7}{'steps/s':>10}{'per core':>10}")
    for r in rows:
        print(f"{r['observation']:<12}{r['policy']:<10}{r['processes']:>6}{r['steps']:>7}{r['steps_per_s']:>10}"
              f"{r['steps_per_s_per_core']:>10}")
    parts = components(200, args.seed)
    print("\nms per call (one process, one thread):")
    for name, ms in parts.items():
        print(f"  {name:<22}{ms:>8.2f}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rows": rows, "components_ms": parts, "seed": args.seed, "cpus": os.cpu_count()}, f, indent=1)


if __name__ == "__main__":
    main()
