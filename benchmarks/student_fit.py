"""How well a DAgger student fits the states it was taught on: a training checkpoint's aggregated
dataset (every visited state with its teacher's label) against the student's own answers.

    typist train --algo fovea --config models/eq7/eq7-fovea-view.yaml --seed 0 --out data/eq7-fovea-view/fovea.pt
    python benchmarks/student_fit.py data/eq7-fovea-view/fovea.ckpt --config models/eq7/eq7-fovea-view.yaml

An arm's episode ends with its first press, so a student that says "press" on a small share of the
states where its teacher moves still presses early in many episodes: the share, its chance over an
episode's steps, and the share of the teacher's presses the student makes. For an offset student
(`offset_range_mm`) the "move" error is its estimate's of where the key is (within the range), and it
says "press" where that estimate is within the tolerance. Prints one JSON object.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from typist.learning.config import load_config
from typist.learning.distill import DistillAgent
from typist.learning.networks import to_batch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("checkpoint", type=Path, help="the .ckpt a `typist train --algo fovea` run writes beside its model")
    ap.add_argument("--config", type=Path, help="the run's --config (its state, network and settings)")
    ap.add_argument("--every", type=int, default=5, help="use every Nth state (the dataset is large)")
    args = ap.parse_args()
    state = torch.load(args.checkpoint / "state.pt", weights_only=True)     # learning.train writes it
    cfg = load_config(state["algo"], args.config)
    data = state["agent"]
    agent = DistillAgent(cfg, 0)
    agent.actor.load_state_dict(data["actor"])       # the network alone: the dataset is read from `data`
    agent.actor.eval()
    idx = torch.arange(0, len(data["obs"]), args.every)
    with torch.no_grad():
        sides = data.get("sides")                    # a travel student's travel, beside each state
        out = torch.cat([agent.actor(to_batch(data["obs"][i].float() / 255, agent.in_channels),
                                     None if sides is None else sides[i])
                         for i in idx.split(512)]).view(-1, 2, 3)
    label = data["labels"].view(-1, 2, 3)[idx]
    live = data["masks"][idx] > 0                        # the arm had not pressed yet
    scale_mm = agent.offset_range_mm or cfg["step_mm"]     # what one unit of the x/y outputs is
    move_mm = ((out[..., :2] - label[..., :2]) ** 2).sum(-1).sqrt() * scale_mm
    press_label = (label[..., 2] > 0.5) & live
    says_press = ((out[..., :2] * scale_mm).norm(dim=-1) <= cfg["press_tolerance_mm"] if agent.offset_range_mm
                  else out[..., 2] >= agent.press_threshold)
    false_rate = float(says_press[live & ~press_label].float().mean())
    steps = int(state.get("steps", 0)) / max(int(state.get("episode", 1)), 1)
    print(json.dumps({
        "checkpoint": str(args.checkpoint), "episode": state.get("episode"), "states": len(data["obs"]),
        "states_used": len(idx), "move_error_mm_mean": round(float(move_mm[live].mean()), 3),
        "move_error_mm_median": round(float(move_mm[live].median()), 3),
        "teacher_presses": int(press_label.sum()),
        "student_presses_where_teacher_presses": round(float(says_press[press_label].float().mean()), 4),
        "student_presses_where_teacher_moves": round(false_rate, 4),
        "mean_steps_per_episode": round(steps, 1),
        "early_press_chance_over_mean_episode": round(1 - (1 - false_rate) ** steps, 3),
    }))


if __name__ == "__main__":
    main()
