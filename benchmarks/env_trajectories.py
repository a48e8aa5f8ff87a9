"""Episodes of `typist/ReferenceKeys-v0` under hand-written policies, step by step, to see Eq. 8 at work.

  random      uniform random actions
  true-key    walks both fingertips to the true 'A'/'L' centres (ground truth) and presses both at once
  one-by-one  the same, but the left arm presses first, then the right
  5 mm off    both variants aiming 5 mm to the right of the true centres (still on the keys)
  idle        never moves or presses (truncated after 30 steps)

    python benchmarks/env_trajectories.py --seed 7 --keyboard A --out trajectories.json
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from typist.learning.env import ReferenceKeysEnv
from typist.learning.reference_policies import TrueKeyPolicy, random_policy


def case(before: dict, info: dict) -> str:
    """Which line of Eq. 8 this step's reward came from."""
    new = [arm for arm in ("left", "right") if info["pressed"][arm] is not None and before[arm] is None]
    if len(new) == 2:
        return "press(L) and press(R)"
    return f"press({new[0][0].upper()}) only" if new else "no key pressed"


def episode(env: ReferenceKeysEnv, policy: str, seed: int) -> dict:
    obs, start = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    act = {"random": lambda: random_policy(env, rng), "true-key": TrueKeyPolicy(env),
           "one-by-one": TrueKeyPolicy(env, together=False), "5 mm off": TrueKeyPolicy(env, offset_mm=5.0),
           "5 mm off, one-by-one": TrueKeyPolicy(env, together=False, offset_mm=5.0),
           "idle": lambda: np.zeros(6, np.float32)}[policy]
    steps, total = [], 0.0
    pressed = {"left": None, "right": None}
    while True:
        a = act()
        obs, reward, terminated, truncated, info = env.step(a)
        total += reward
        steps.append({"step": info["steps"], "action": np.round(a.astype(float), 2).tolist(), "reward": round(reward, 4),
                      "case": case(pressed, info), "pressed": dict(info["pressed"]),
                      "press_error_mm": {k: None if v is None else round(v, 2) for k, v in info["press_error_mm"].items()}})
        pressed = dict(info["pressed"])
        if terminated or truncated:
            break
    return {"policy": policy, "seed": seed, "keyboard": info["keyboard"],
            "start_error_mm": {k: round(v, 1) for k, v in start["start_error_mm"].items()}, "steps": steps, "return": round(total, 4), "terminated": terminated, "truncated": truncated,
            "success": info["success"], "keys": info["keys"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--keyboard", default="A")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    env = ReferenceKeysEnv(keyboards=args.keyboard, observation="hddpg", randomize=True)
    runs = []
    plan = [("random", args.seed + i) for i in range(3)] + [(p, args.seed) for p in (
        "true-key", "one-by-one", "5 mm off", "5 mm off, one-by-one", "idle")]
    for policy, seed in plan:
        run = episode(env, policy, seed)
        runs.append(run)
        print(f"\n== {policy}, keyboard {run['keyboard']}, seed {seed}: return {run['return']}, "
              f"{'terminated' if run['terminated'] else 'truncated'} after {len(run['steps'])} steps, "
              f"start error {run['start_error_mm']} mm, "
              f"keys {run['keys']}, success {run['success']}")
        for s in run["steps"]:
            if s["case"] != "no key pressed" or s is run["steps"][-1] or policy == "random":
                print(f"  step {s['step']:>2}  action {s['action']}  reward {s['reward']:>8}  {s['case']:<22} "
                      f"pressed {s['pressed']}  error mm {s['press_error_mm']}")
    env.close()
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"seed": args.seed, "keyboard": args.keyboard, "runs": runs}, f, indent=1)


if __name__ == "__main__":
    main()
