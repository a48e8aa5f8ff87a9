"""The keyboard detector alone (perception/keyboard_detector.py) over layouts x randomised scenes.

Each scene is `open_sim(layout, seed, randomize=True)`; the detector gets the head camera's frame with
the *true* camera pose and table height, so what it reports is the fit's own error, not the camera
calibration's: the distance in the table plane from where the fit puts 'A' and 'L' to their true
centres (the worse of the two), or the error it raised (a false "wrong layout", "no keyboard").
Layouts: the built-ins and the reference presets (shared/reference/kle), or the files given
(e.g. keyboard-layout-editor's own presets and samples, kept out of this repository); a layout
without 'A' and 'L' is left out. Prints the failures and a summary; --out writes every row as JSON;
--baseline REV runs the same at another revision (a temporary worktree) and prints the two side by side.

    python benchmarks/detector_sweep.py --seeds 80 88 --layouts 'kle/*.json' --jobs 2 --baseline 8c95035
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from revision import revision_tree

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "reference" / "kle"
FAR_MM = 5.0            # a fit further than this from 'A' or 'L' counts as found in the wrong place


def scene(args: tuple[str, int]) -> dict:
    """One layout x seed: the fit's error at 'A' and 'L' (mm), or the error's kind and message."""
    import numpy as np

    from typist.drivers.sim import open_sim
    from typist.keyboard import BUILTIN_NAMES, builtin_keyboard, load_keyboard, reference_keys
    from typist.perception.keyboard_detector import DetectionError, detect_keyboard
    layout, seed = args
    kb = builtin_keyboard(layout) if layout in BUILTIN_NAMES else load_keyboard(layout)
    driver, truth = open_sim(kb, seed, randomize=True)
    world = driver._world
    row = {"layout": Path(layout).name, "seed": seed}
    try:
        det = detect_keyboard(driver.camera_frame(), kb, driver.model.camera.intrinsics(),
                              world.true_camera_pose(), world.table_z)
        keys = reference_keys(kb)
        fitted = det.to_base(np.array([k.center for k in keys]), kb.height_mm)
        row.update(found=True, error_mm=round(max(float(np.linalg.norm(p[:2] - truth.key_centre(k.index)[:2]))
                                                  for k, p in zip(keys, fitted)) * 1000, 2),
                   mismatch=round(det.mismatch, 3))
    except DetectionError as e:
        row.update(found=False, error=type(e).__name__, message=str(e))
    driver.close()
    return row


def layouts(patterns: list[str]) -> list[str]:
    from typist.keyboard import BUILTIN_NAMES, KeyboardError, builtin_keyboard, load_keyboard, reference_keys
    files = [f for p in patterns for f in ([p] if p in BUILTIN_NAMES else sorted(glob.glob(p)))] if patterns else \
        list(BUILTIN_NAMES) + sorted(str(f) for f in REFERENCE.glob("*.json"))
    out = []
    for f in dict.fromkeys(files):
        try:
            reference_keys(builtin_keyboard(f) if f in BUILTIN_NAMES else load_keyboard(f))
        except (KeyboardError, ValueError):
            continue
        out.append(f)
    return out


def summary(rows: list[dict]) -> dict:
    near = sum(1 for r in rows if r["found"] and r["error_mm"] < FAR_MM)
    far = [r for r in rows if r["found"] and r["error_mm"] >= FAR_MM]
    errors = [r["error_mm"] for r in rows if r["found"] and r["error_mm"] < FAR_MM]
    return {"scenes": len(rows), "found_near": near, "found_far": len(far), "refused": len(rows) - near - len(far),
            "mean_error_mm": round(sum(errors) / max(len(errors), 1), 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs=2, default=(100, 106), metavar=("FROM", "TO"), help="seeds FROM..TO-1")
    ap.add_argument("--layouts", nargs="*", default=[], help="layout files (globs); default the built-ins and reference presets")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--baseline", metavar="REV", help="also run at this git revision and compare")
    ap.add_argument("--out", default=None)
    ap.add_argument("--rows", help=argparse.SUPPRESS)     # internal: write this revision's rows to this file
    args = ap.parse_args()
    todo = [(f, s) for f in layouts(args.layouts) for s in range(*args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(scene, todo))
    if args.rows:
        Path(args.rows).write_text(json.dumps(rows))
        return
    before = None
    if args.baseline:
        with revision_tree(args.baseline) as tree:
            out = Path(tree) / "rows.json"
            cmd = [sys.executable, str(Path(__file__).resolve()), "--seeds", *map(str, args.seeds), "--jobs",
                   str(args.jobs), "--rows", str(out), "--layouts", *dict.fromkeys(f for f, _ in todo)]
            subprocess.run(cmd, check=True, env={**os.environ, "PYTHONPATH": str(tree)})
            before = json.loads(out.read_text())
    for i, r in enumerate(rows):
        was = before[i] if before else None
        if not (r["found"] and r["error_mm"] < FAR_MM) or (was and not (was["found"] and was["error_mm"] < FAR_MM)):
            now = f"{r['error_mm']} mm" if r["found"] else r["error"]
            then = "" if was is None else f"   before: {was['error_mm']} mm" if was["found"] else f"   before: {was['error']}"
            print(f"{r['layout']:<32} seed {r['seed']:<5} {now}{then}")
    print("now   ", summary(rows))
    if before:
        print("before", summary(before))
        same = sum(1 for a, b in zip(rows, before) if a.get("error_mm") == b.get("error_mm") and a["found"] == b["found"])
        print(f"identical rows: {same} of {len(rows)}")
    if args.out:
        Path(args.out).write_text(json.dumps({"rows": rows, "before": before, "seeds": list(args.seeds),
                                              "baseline": args.baseline}, indent=1))


if __name__ == "__main__":
    main()
