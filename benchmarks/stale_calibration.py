"""What a stored camera calibration does in a scene whose camera has moved since it was made.

For each seed S (randomised scenes, `calibrate` with the `scripted` policy, one $TYPIST_HOME for the
whole run): scene S calibrates under setup "S" (measured), scene S again under "S" (the stored one:
reused), then scene S + 1000, whose camera is mounted otherwise, under "S": a knocked camera, as far
as the file can tell. Each row: what became of the stored calibration (`stored`, `checked_px`: the
check's worst ball from where it puts it), the camera's error against the truth afterwards, and the
first presses (success, error at 'A' and 'L'). At a revision before the check (--baseline), `stored`
is absent and the moved scene reuses the file as it is.

    python benchmarks/stale_calibration.py --seeds 40 41 42 43 44 45 --baseline 8c95035~2
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from revision import revision_tree

KEYBOARDS = ["A", "B", "C", "D", "E", "laptop-a", "laptop-b"]


def run(seed: int, setup: str, keyboard: str) -> dict:
    from typist.calibrate import calibrate
    from typist.drivers.sim import open_sim
    from typist.keyboard import builtin_keyboard
    from typist.policies import get_policy
    from typist.scoring import camera_error, press_errors_mm
    kb = builtin_keyboard(keyboard)
    driver, truth = open_sim(kb, seed, randomize=True)
    driver.setup_id = setup
    cal = calibrate(driver, kb, get_policy("scripted"))
    quality = cal.camera.quality()
    row = {"scene": seed, "setup": setup, "keyboard": keyboard, "stored": quality.get("stored"),
           "checked_px": quality.get("checked_px"), "camera_error_mm": camera_error(driver, truth)["mm"],
           "first_press_success": cal.success, "press_error_mm": press_errors_mm(cal, truth, kb),
           "sim_seconds": round(cal.sim_seconds, 2)}
    driver.close()
    return row


def sweep(seeds: list[int]) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as home:
        os.environ["TYPIST_HOME"] = home
        for seed in seeds:
            kb = KEYBOARDS[seed % len(KEYBOARDS)]
            for scene in (seed, seed, seed + 1000):
                rows.append(run(scene, f"seed{seed}", kb))
                print(json.dumps(rows[-1]), flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[40, 41, 42, 43, 44, 45])
    ap.add_argument("--baseline", metavar="REV", help="also run at this git revision")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rows = sweep(args.seeds)
    before = None
    if args.baseline:
        with revision_tree(args.baseline) as tree:
            script = (f"import sys, json; sys.path.insert(0, {str(Path(__file__).resolve().parent)!r}); "
                      f"import stale_calibration as s; print('ROWS', json.dumps(s.sweep({args.seeds!r})))")
            out = subprocess.run([sys.executable, "-c", script], env={**os.environ, "PYTHONPATH": str(tree)},
                                 cwd=tree, capture_output=True, text=True, check=True)   # (not this checkout's)
            before = json.loads(next(line for line in out.stdout.splitlines() if line.startswith("ROWS"))[5:])
    for label, table in (("now", rows), ("before", before)):
        if table is None:
            continue
        moved = table[2::3]
        print(f"{label}: the moved scenes' camera {min(r['camera_error_mm'] for r in moved):.1f}-"
              f"{max(r['camera_error_mm'] for r in moved):.1f} mm off, first presses "
              f"{sum(r['first_press_success'] for r in moved)}/{len(moved)}; stored: "
              f"{[r['stored'] for r in moved]}, checked px {[r['checked_px'] for r in table]}")
    if args.out:
        Path(args.out).write_text(json.dumps({"rows": rows, "before": before, "seeds": args.seeds}, indent=1))


if __name__ == "__main__":
    main()
