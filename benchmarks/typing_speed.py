"""Typing benchmark: a text typed on keyboards x seeds through the CLI's own code path; prints one row
per run (typed, exact, wpm, retries, ...) and a summary, and writes them as JSON.

    python benchmarks/typing_speed.py --seeds 0 1 2 3 4 --out typing.json
    python benchmarks/typing_speed.py --randomize --seeds 0 1 2 3 4 --jobs 2    # the realistic scenes, and the KLE presets
    python benchmarks/typing_speed.py --randomize --keyboards --jobs 2            # the KLE presets alone (--kle with no files: none)

Every run starts without a camera calibration (a fresh $TYPIST_HOME), so each measures its own.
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
KLE = Path(__file__).resolve().parents[2] / "shared" / "reference" / "kle"


def run(text: str, kb_args: list[str], label: str, seed: int, extra: list[str]) -> dict:
    from typist import cli
    buf = io.StringIO()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as home:
        os.environ["TYPIST_HOME"] = home
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
            code = cli.main(["type", text, *kb_args, "--seed", str(seed), "--json", *extra])
    row = json.loads(buf.getvalue().strip().splitlines()[-1])
    row.update(label=label, exit_code=code, wall_seconds=round(time.perf_counter() - start, 2))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--text", default=PANGRAM)
    ap.add_argument("--keyboards", nargs="*", default=["A", "B", "C", "D", "E", "laptop-a", "laptop-b"])
    ap.add_argument("--kle", nargs="*", default=[str(p) for p in sorted(KLE.glob("*.json"))])
    ap.add_argument("--seeds", nargs="*", type=int, default=[0, 1, 2, 3, 4])
    ap.add_argument("--kle-seeds", nargs="*", type=int, default=[0])
    ap.add_argument("--randomize", action="store_true", help="randomised looks and unknowns (typist type --randomize)")
    ap.add_argument("--extra", action="append", default=[],
                    help="one more typist type option (repeatable), e.g. --extra=--no-closed-loop --extra=--tilt=8")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    extra = [*args.extra, *(["--randomize"] if args.randomize else [])]
    runs = [(["--keyboard", k], k, s) for k in args.keyboards for s in args.seeds]
    runs += [(["--keyboard-file", f], Path(f).name, s) for f in args.kle for s in args.kle_seeds]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(run, args.text, kb_args, label, seed, extra) for kb_args, label, seed in runs]
        rows = []
        for (_, label, seed), fut in zip(runs, futures):
            row = fut.result()
            rows.append(row)
            if "error" in row:       # refused before moving (a bad keyboard file, characters it lacks)
                print(f"{label:16s} seed {seed}: error (exit {row['exit_code']}): {row['error']}", flush=True)
                continue
            print(f"{label:16s} seed {seed}: exact={row['exact']!s:5s} wpm={row['wpm']} keystrokes={row['keystrokes']} "
                  f"wrong={row['wrong_keystrokes']} corrections={row['corrections']} "
                  f"reference first press={row.get('reference_success')} retries={row.get('retries')} "
                  f"wall={row['wall_seconds']} s{' stopped: ' + row['stopped'] if row.get('stopped') else ''} "
                  f"typed={row['typed']!r}", flush=True)
    exact = sum(r.get("exact", False) for r in rows)
    wpms = [r["wpm"] for r in rows if r.get("wpm")]
    refused = sum("error" in r for r in rows)
    print(f"exact {exact}/{len(rows)}{f' ({refused} refused)' if refused else ''}; wrong keystrokes "
          f"{sum(r.get('wrong_keystrokes', 0) for r in rows)}, corrections "
          f"{sum(r.get('corrections', 0) for r in rows)}, reference retries {sum(r.get('retries') or 0 for r in rows)}; "
          f"WPM mean {sum(wpms) / max(len(wpms), 1):.1f}, min {min(wpms, default=0):.1f}, max {max(wpms, default=0):.1f}; "
          f"wall {time.perf_counter() - start:.0f} s ({args.jobs} jobs)")
    if args.out:
        args.out.write_text(json.dumps({"text": args.text, "extra": extra, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
