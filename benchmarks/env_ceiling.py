"""How well a perfect policy can do in `typist/ReferenceKeys-v0`: the true-key policy (it reads the true
'A'/'L' centres) per keyboard and start rule. Episodes it cannot finish show where the start points
are too far off for 30 steps of 2 mm, an upper bound on any learned policy's success.

    python benchmarks/env_ceiling.py --episodes 30 --seed 0 --out env_ceiling.json
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from typist.keyboard import BUILTIN_NAMES
from typist.learning.env import ReferenceKeysEnv
from typist.learning.reference_policies import TrueKeyPolicy


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rows = []
    print(f"{'keyboard':<10}{'start':<6}{'success':>9}{'start error A / L (mm)':>26}{'steps':>7}")
    for name in BUILTIN_NAMES:
        for rule in ("eq7", "fit"):
            env = ReferenceKeysEnv(keyboards=name, start=rule)
            ok, starts, steps = 0, [], []
            for i in range(args.episodes):
                _, info = env.reset(seed=args.seed + i)
                starts.append([info["start_error_mm"]["left"], info["start_error_mm"]["right"]])
                policy = TrueKeyPolicy(env)
                while True:
                    _, _, terminated, truncated, out = env.step(policy())
                    if terminated or truncated:
                        break
                ok += out["success"]
                steps.append(out["steps"])
            env.close()
            start = np.mean(starts, axis=0)
            rows.append({"keyboard": name, "start": rule, "episodes": args.episodes, "success_rate": ok / args.episodes,
                         "start_error_mm": {"A": round(float(start[0]), 1), "L": round(float(start[1]), 1)},
                         "mean_steps": round(float(np.mean(steps)), 1), "seeds": [args.seed, args.seed + args.episodes - 1]})
            r = rows[-1]
            print(f"{name:<10}{rule:<6}{r['success_rate']:>9.1%}{start[0]:>14.1f} / {start[1]:<9.1f}{r['mean_steps']:>7}",
                  flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rows": rows, "seed": args.seed}, f, indent=1)


if __name__ == "__main__":
    main()
