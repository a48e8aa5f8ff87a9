"""Fault benchmark: every injected fault kind x keyboards x seeds, typed through the CLI's own code path
(`typist type --fault ...`); a table of runs finished exactly / stopped cleanly / wrong, per kind.

    python benchmarks/faults.py --randomize --seeds 0 1 2 --jobs 2 --out faults.json

"wrong" is a run that ended with a character the text does not have still standing, or that was not exact
without saying why it stopped: the goal is none. Recoverable faults (a bumped keyboard, a chattering
switch, a lost or late keystroke, camera gaps, a slow arm) should finish exactly; the others (a dead key
no other key can stand in for, a jammed key, a blocked arm) should stop cleanly.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

PANGRAM = "The quick brown fox jumps over the lazy dog."
# (kind, spec, recoverable): positions are characters of the pangram; the bump is the largest.
FAULTS = [
    ("bump", "bump@10:15,4", True),
    ("chatter", "chatter:o", True),
    ("lose", "lose@7", True),
    ("late", "late@7", True),
    ("camera black", "camera:black@0", True),
    ("camera frozen", "camera:frozen@0", True),
    ("camera none", "camera:none@0", True),
    ("lag", "lag:left", True),
    ("dead", "dead:o", False),
    ("sticky", "sticky:e", False),
    ("stall", "stall:right@12", False),
]


def run(text: str, keyboard: str, seed: int, spec: str, extra: list[str]) -> dict:
    from typist import cli
    buf = io.StringIO()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as home:
        os.environ["TYPIST_HOME"] = home
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
            code = cli.main(["type", text, "--keyboard", keyboard, "--seed", str(seed), "--json", "--fault", spec, *extra])
    row = json.loads(buf.getvalue().strip().splitlines()[-1])
    row.update(keyboard_name=keyboard, spec=spec, exit_code=code, wall_seconds=round(time.perf_counter() - start, 2))
    return row


def outcome(row: dict) -> str:
    standing_wrong = not row["text"].startswith(row["typed"])
    if row["exact"]:
        return "exact"
    if row.get("stopped") and not standing_wrong:
        return "stopped"
    return "wrong"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--text", default=PANGRAM)
    ap.add_argument("--keyboards", nargs="*", default=["A", "B", "C", "D", "E", "laptop-a", "laptop-b"])
    ap.add_argument("--seeds", nargs="*", type=int, default=[0, 1, 2])
    ap.add_argument("--kinds", nargs="*", default=[k for k, _, _ in FAULTS])
    ap.add_argument("--randomize", action="store_true", help="randomised looks and unknowns (typist type --randomize)")
    ap.add_argument("--extra", action="append", default=[],
                    help="one more typist type option (repeatable), e.g. --extra=--tilt=8 --extra=--yaw-range=10")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    extra = (["--randomize"] if args.randomize else []) + args.extra
    faults = [f for f in FAULTS if f[0] in args.kinds]
    runs = [(kind, spec, ok, kb, seed) for kind, spec, ok in faults for kb in args.keyboards for seed in args.seeds]
    start = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(run, args.text, kb, seed, spec, extra) for _, spec, _, kb, seed in runs]
        for (kind, spec, ok, kb, seed), fut in zip(runs, futures):
            row = fut.result()
            row.update(kind=kind, recoverable=ok, outcome=outcome(row))
            rows.append(row)
            print(f"{kind:14s} {kb:9s} seed {seed}: {row['outcome']:7s} wpm={row['wpm']} corrections={row['corrections']} "
                  f"violations={row['safety']['violations']} wall={row['wall_seconds']} s"
                  f"{' stopped: ' + row['stopped'] if row.get('stopped') else ''}", flush=True)
    print(f"\n{'fault':14s} {'runs':>5s} {'exact':>6s} {'stopped':>8s} {'wrong':>6s}")
    for kind, _, _ in faults:
        mine = [r for r in rows if r["kind"] == kind]
        counts = {o: sum(r["outcome"] == o for r in mine) for o in ("exact", "stopped", "wrong")}
        print(f"{kind:14s} {len(mine):5d} {counts['exact']:6d} {counts['stopped']:8d} {counts['wrong']:6d}")
    recoverable = [r for r in rows if r["recoverable"]]
    exact = sum(r["outcome"] == "exact" for r in recoverable)
    wrong = sum(r["outcome"] == "wrong" for r in rows)
    violations = sum(r["safety"]["violations"] for r in rows)
    print(f"\nrecoverable faults finished exactly: {exact}/{len(recoverable)} "
          f"({100 * exact / max(len(recoverable), 1):.1f}%); runs left wrong: {wrong}/{len(rows)}; "
          f"safety-limit violations: {violations}; wall {time.perf_counter() - start:.0f} s ({args.jobs} jobs)")
    if args.out:
        args.out.write_text(json.dumps({"text": args.text, "extra": extra, "seeds": args.seeds, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
