"""The trained reference-key agents side by side, from their model files and training logs.

    python benchmarks/agent_report.py [--models models]

Prints one markdown row per agent: the command that trained it, episodes, environment steps, wall
time, the held-out evaluations (success and press error at every evaluation, the best one shipped)
the episodes it took to first reach 96% on the held-out scenes, and the shipped policy on the fresh
test scenes (models trained before the trainer ran them have none).
"""
from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import torch

from typist.learning.train import describe_test
from typist.policies import POLICY_KIND


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--models", type=Path, default=Path(__file__).resolve().parents[1] / "models")
    args = ap.parse_args()
    print("| agent | episodes | env steps | wall (s) | held-out success by episode | best (episode) | "
          "press error at best | episodes to 96% | test scenes |")
    print("|---|---|---|---|---|---|---|---|---|")
    for path in sorted(args.models.glob("*.pt")):
        data = torch.load(path, weights_only=True)
        if data.get("kind") != POLICY_KIND:
            continue
        meta = data["meta"]
        best = json.loads(meta["best"])
        evals = list(csv.DictReader(path.with_suffix(".eval.csv").open()))
        curve = ", ".join(f"{int(r['episode'])}: {float(r['success_rate']):.0%}" for r in evals)
        err = best.get("mean_error_mm")
        print(f"| {path.stem} | {meta['episodes']} | {meta['env_steps']} | {meta['train_seconds']} | {curve} | "
              f"{best.get('success_rate', 0):.1%} ({best.get('episode')}) | "
              f"{'-' if err is None else f'{err:.2f} mm'} | {meta['episodes_to_96'] or 'not reached'} | {_test(meta)} |")
        print(f"|  | `{meta['command']}` |  |  |  |  |  |  |  |")


def _test(meta: dict) -> str:
    test = json.loads(meta.get("test") or "{}")
    return f"{describe_test(test)} of {test['scenes']}" if test else "-"


if __name__ == "__main__":
    main()
