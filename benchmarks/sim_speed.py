"""Wall time of the simulator's everyday jobs (`typist calibrate`, `typist type`, `typist bench`), this
checkout against another git revision, side by side in one run: each job runs in a fresh process with a
fresh $TYPIST_HOME (so each measures its own camera calibration), the revision's run just before this
checkout's, round after round, so both see the machine alike. It also says whether the two printed the
same JSON (every field but the wall-clock ones): a faster simulator must not change what it simulates.

    python benchmarks/sim_speed.py --baseline bd30778 --rounds 2 --out sim_speed.json
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from revision import ROOT, revision_tree

PANGRAM = "The quick brown fox jumps over the lazy dog."
JOBS = {
    "calibrate E": ["calibrate", "--keyboard", "E", "--seed", "3", "--randomize"],
    "type A": ["type", PANGRAM, "--keyboard", "A", "--seed", "0", "--randomize"],
    "type laptop-b": ["type", PANGRAM, "--keyboard", "laptop-b", "--seed", "1", "--randomize"],
    "bench D, 3 trials": ["bench", "--keyboard", "D", "--trials", "3", "--policy", "scripted", "--randomize"],
}
WALL_CLOCK = {"wall_seconds", "seconds", "wall_s", "created"}     # fields that time the run, not the scene


def _scene_only(value):
    if isinstance(value, dict):
        return {k: _scene_only(v) for k, v in value.items() if k not in WALL_CLOCK}
    if isinstance(value, list):
        return [_scene_only(v) for v in value]
    return value


def run(tree: Path, args: list[str]) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as home:
        env = {**os.environ, "PYTHONPATH": str(tree), "TYPIST_HOME": home}
        start = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "typist.cli", *args, "--json"], env=env, capture_output=True,
                             text=True, cwd=tree)
        seconds = time.perf_counter() - start
    if out.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(args)} at {tree} exited {out.returncode}:\n{out.stderr[-2000:]}")
    return seconds, json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", metavar="REV", required=True, help="the git revision to compare with")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--jobs", nargs="*", default=list(JOBS), help=f"which of: {', '.join(JOBS)}")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    times: dict[str, dict[str, list[float]]] = {j: {"before": [], "now": []} for j in args.jobs}
    same: dict[str, bool] = {}
    with revision_tree(args.baseline) as tree:
        for r in range(args.rounds):
            for job in args.jobs:
                t0, before = run(tree, JOBS[job])
                t1, now = run(ROOT, JOBS[job])
                times[job]["before"].append(t0)
                times[job]["now"].append(t1)
                same[job] = same.get(job, True) and _scene_only(before) == _scene_only(now)
                print(f"round {r + 1} {job:18s} {args.baseline}: {t0:6.1f} s   now: {t1:6.1f} s   "
                      f"same JSON: {same[job]}", flush=True)
    print(f"\n{'job':18s}{args.baseline:>12s}{'now':>10s}{'ratio':>8s}  same JSON (all but wall-clock fields)")
    rows = []
    for job in args.jobs:
        b, n = statistics.median(times[job]["before"]), statistics.median(times[job]["now"])
        rows.append({"job": job, "before_s": round(b, 1), "now_s": round(n, 1), "ratio": round(b / n, 2),
                     "same_json": same[job], "args": JOBS[job]})
        print(f"{job:18s}{b:12.1f}{n:10.1f}{b / n:8.2f}  {same[job]}")
    if args.out:
        args.out.write_text(json.dumps({"baseline": args.baseline, "rounds": args.rounds, "rows": rows,
                                        "times": times}, indent=1))


if __name__ == "__main__":
    main()
