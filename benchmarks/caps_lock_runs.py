"""Capitals in a row typed with Caps Lock against a Shift for each, side by side: the same scenes
(a `scripted` calibration in a fresh simulator each), `typewriter.CAPS_RUN_SHIFTS` as shipped and set
to never. Prints one JSON row per scene and text, then the mean simulated seconds of each.

    python benchmarks/caps_lock_runs.py --keyboards A C E laptop-a --seeds 13 14 --jobs 2
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

TEXTS = ["HELLO WORLD THIS IS LOUD", "Call NASA now, the USB PORT is OK.", "an OK day, go NASA go"]
NEVER = 10 ** 9


def scene(job: tuple) -> dict:
    name, seed, randomize, shifts, text = job
    from typist import typewriter
    from typist.calibrate import calibrate
    from typist.drivers.sim import open_sim
    from typist.editor import Editor
    from typist.keyboard import builtin_keyboard
    from typist.policies import get_policy
    typewriter.CAPS_RUN_SHIFTS = shifts
    kb = builtin_keyboard(name)
    driver, _ = open_sim(kb, seed, randomize=randomize)
    try:
        cal = calibrate(driver, kb, get_policy("scripted"), save_camera=False)
        editor = Editor(kb)
        editor.feed(cal.events)
        report = typewriter.type_text(driver, kb, cal.frame, text, editor)
        caps = sum(e.down and e.name == "caps lock" for e in report.events)
        return {"keyboard": name, "seed": seed, "randomize": randomize, "caps_lock": shifts != NEVER,
                "text": text, "exact": report.exact, "sim_seconds": round(report.sim_seconds, 3),
                "caps_lock_presses": caps, "caps_lock_left_on": editor.caps_lock, "corrections": report.corrections}
    finally:
        driver.close()


def main() -> None:
    from typist.typewriter import CAPS_RUN_SHIFTS
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keyboards", nargs="+", default=["A", "C", "E", "laptop-a"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[13, 14])
    ap.add_argument("--texts", nargs="+", default=TEXTS)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    jobs = [(k, s, rz, shifts, t) for k in args.keyboards for s in args.seeds for rz in (False, True)
            for t in args.texts for shifts in (NEVER, CAPS_RUN_SHIFTS)]
    rows = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for row in pool.map(scene, jobs):
            rows.append(row)
            print(json.dumps(row), flush=True)
    for t in args.texts:
        got = {c: [r for r in rows if r["text"] == t and r["caps_lock"] == c] for c in (False, True)}
        print(json.dumps({"text": t, **{("caps_lock" if c else "shift_each"): {
            "mean_sim_seconds": round(sum(r["sim_seconds"] for r in v) / len(v), 3),
            "exact": f"{sum(r['exact'] for r in v)}/{len(v)}"} for c, v in got.items()}}))


if __name__ == "__main__":
    main()
