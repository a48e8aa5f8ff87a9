"""An offset student's episode step by step: where it says each key is against where the key truly is
(the simulator's truth, read here only to score), and what it did. How a miss comes about: an estimate
locked on a neighbour key from the first steps, or one that wanders near the end.

    python benchmarks/student_trace.py --policy models/eq7/fovea-seen-offset.pt \
        --config models/eq7/eq7-fovea-seen-offset.yaml --scene A:920000009 --scene B:920000014

`--scene KEYBOARD:SEED` (repeatable): the environment's seed, as in `heldout_eval.py --episodes` rows.
Prints one row per step (mm, the action's axes, left x y then right x y) and each episode's presses.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from typist.learning.config import load_config
from typist.learning.networks import to_batch
from typist.learning.train import make_agent, make_env
from typist.model_files import load_model
from typist.policies import POLICY_KIND


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--policy", required=True, type=Path, help="an offset student's model file")
    ap.add_argument("--config", required=True, type=Path, help="the config it was trained with (fovea's)")
    ap.add_argument("--start", default="eq7")
    ap.add_argument("--scene", action="append", required=True, help="KEYBOARD:SEED")
    args = ap.parse_args()
    cfg = {**load_config("fovea", args.config), "start": args.start}
    if not cfg.get("offset_range_mm"):
        raise SystemExit("error: --policy must be an offset student (its config sets offset_range_mm)")
    agent = make_agent(cfg, 0)
    agent.policy_module().load_state_dict(load_model(args.policy, POLICY_KIND, "check --policy")["state_dict"])
    env, scale = make_env(cfg), cfg["offset_range_mm"]
    side_key = getattr(agent, "side_state_key", None)
    for spec in args.scene:
        keyboard, seed = spec.split(":")
        obs, info = env.reset(seed=int(seed), options={"keyboard": keyboard})
        print(f"== {keyboard} seed {seed}: step, estimate (mm), truth (mm), press")
        over = False
        while not over:
            side = info[side_key] if side_key else None
            with torch.no_grad():
                extra = None if side is None else torch.as_tensor(side)
                out = agent.actor(to_batch(obs, agent.in_channels), extra)[0].numpy()
            estimate = np.clip(out[[0, 1, 3, 4]], -1, 1) * scale
            truth = -info["teacher_state"][[0, 1, 3, 4]] * 10        # the key's offset from the true fingertip
            action = agent.act(obs, False, side)
            print(f"{info.get('steps', 0):>3} {np.round(estimate, 1)} {np.round(truth, 1)} {action[[2, 5]]}")
            obs, _, terminated, truncated, info = env.step(action)
            over = terminated or truncated
        errors = {arm: None if e is None else round(e, 1) for arm, e in info["press_error_mm"].items()}
        print(f"pressed {info['pressed']}, {errors} mm from the centres, success {info['success']}")


if __name__ == "__main__":
    main()
