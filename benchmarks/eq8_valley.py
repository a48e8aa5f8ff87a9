"""Why pressing at once traps one-step learners far from the keys: the discounted return of walking
both fingertips k steps of 2 mm straight at their keys and then pressing them together (Eq. 8),
against pressing where they start. Far enough out, every step closer is worth less than the one
before until the last few: a valley between "press now" and the 51 of a press on the key, which
exploration has to cross before any update can see the other side.

    python benchmarks/eq8_valley.py --start-mm 12 25 37 --gamma 0.98
    python benchmarks/eq8_valley.py --log models/eq7/hddpg.csv models/hddpg.csv   # the scenes a run met
    python benchmarks/eq8_valley.py --progress 2.5      # with the progress reward (a config's progress_reward)

With --log, each training episode's start (its two arms' mean distance, `start_error_mm`) is taken as
both arms' distance: the share of scenes inside the valley (one step closer is worth less than
pressing now) and the steps to its far side (the first k worth more than pressing now).
"""
from __future__ import annotations

import argparse
import csv

import numpy as np

from typist.learning.reward import TOGETHER, eq8, progress

STEP_MM = 2.0


def walk_values(start_mm: float, gamma: float, max_steps: int = 30, together: float = TOGETHER,
                progress_per_cm: float = 0.0) -> np.ndarray:
    """V(k) for k = 0 .. max_steps - 1: k moves of up to 2 mm, then both arms press on the k+1-th step;
    with `progress_per_cm`, each move also earns the progress reward (learning.reward.progress)."""
    def dist_cm(k):
        return max(start_mm - STEP_MM * k, 0.0) / 10
    return np.array([sum(gamma ** j * progress({"left": dist_cm(j), "right": dist_cm(j)},
                                               {"left": dist_cm(j + 1), "right": dist_cm(j + 1)}, progress_per_cm)
                         for j in range(k))
                     + gamma ** k * eq8(dist_cm(k), dist_cm(k), together=together) for k in range(max_steps)])


def valley(start_mm: float, gamma: float, together: float = TOGETHER,
           progress_per_cm: float = 0.0) -> tuple[bool, int | None]:
    """(inside: one step closer is worth less than pressing now though walking on is worth more, the
    first k worth more than k = 0). A start within 1 mm has nothing to gain: not inside."""
    v = walk_values(start_mm, gamma, together=together, progress_per_cm=progress_per_cm)
    beyond = np.nonzero(v[1:] > v[0])[0]
    far = int(beyond[0]) + 1 if len(beyond) else None
    return bool(v[1] < v[0] and far is not None), far


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--start-mm", type=float, nargs="*", default=[12.0, 25.0, 37.0])
    ap.add_argument("--gamma", type=float, default=0.98)
    ap.add_argument("--together", type=float, default=TOGETHER, help="Eq. 8's both-arms bonus (the paper's: 1)")
    ap.add_argument("--progress", type=float, default=0.0,
                    help="the progress reward per cm closed (a training config's progress_reward; 0: Eq. 8 alone)")
    ap.add_argument("--log", nargs="*", default=[], help="training logs (CSV) whose starts to classify")
    args = ap.parse_args()
    for d in args.start_mm:
        v = walk_values(d, args.gamma, together=args.together, progress_per_cm=args.progress)
        inside, far = valley(d, args.gamma, args.together, args.progress)
        print(f"start {d:5.1f} mm: V(k) " + " ".join(f"{x:.2f}" for x in v[:22]))
        print(f"{'':16}{'inside the valley' if inside else 'no valley'}; first k above pressing now: {far}")
    for path in args.log:
        with open(path, newline="") as f:
            starts = [float(r["start_error_mm"]) for r in csv.DictReader(f) if r.get("start_error_mm")]
        classified = (valley(d, args.gamma, args.together, args.progress) for d in starts)
        far = [k for inside, k in classified if inside]   # inside: a far side
        print(f"{path}: {len(starts)} starts, mean {np.mean(starts):.1f} mm; inside the valley "
              f"{len(far) / len(starts):.1%}; its far side {np.median(far) if far else '-'} steps away (median)")


if __name__ == "__main__":
    main()
