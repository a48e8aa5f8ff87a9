"""Layout fuzzing: random keyboard layouts, each typed on through the CLI's own code path.

Each generator seed makes one layout from a base board: the compact 60% (rows turned up to +-10 deg
about their start, gaps of up to 1.5 keys, wider keys) or the full-size ANSI 104 preset (wider keys,
longer gaps), with random metadata (pitch, travel, actuation, the key tops' height) and a random tilt.
A layout the loader refuses (keys on top of each other, out of reach, no Space ...) is counted by
its reason and skipped, so that `--layouts N` typed ones are found. Every typed one is a
`typist type TEXT --keyboard-file F --randomize --yaw-range Y --tilt T`, with `--faults` also one
fault each, drawn from the seed.

    python benchmarks/layout_fuzz.py --base 60 --from 1000 --layouts 30 --jobs 2 --out fuzz.json
    python benchmarks/layout_fuzz.py --base 104 --from 2000 --layouts 16 --jobs 2
    python benchmarks/layout_fuzz.py --base 60 --from 1000 --layouts 20 --faults --jobs 2

The layouts are written to --keep DIR (default: a temporary folder) so a failure can be replayed.
"""
from __future__ import annotations

import argparse
import collections
import json
import multiprocessing
import random
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from typing_speed import KLE, run

TEXT = "Quick wafting zephyrs vex bold Jim; 42 + 17 = 59?"
FAULTS = ["bump@20:10,3", "lose@7", "chatter:e", "late@12", "camera:black@15", "lag:left", "bump@9:14,-5", "dead:5"]


def _metadata(rng: random.Random, name: str, pitch: tuple[float, float], travel: tuple[float, float],
              height: tuple[float, float]) -> dict:
    meta = {"name": name}
    if rng.random() < 0.6:
        meta["pitch_mm"] = round(rng.uniform(*pitch), 2)
    if rng.random() < 0.6:
        meta["travel_mm"] = round(rng.uniform(*travel), 1)
        if rng.random() < 0.5:
            meta["actuation_mm"] = round(meta["travel_mm"] * rng.uniform(0.35, 0.65), 2)
    if rng.random() < 0.6:
        meta["height_mm"] = round(rng.uniform(*height), 1)
    return meta


def _widen(item: dict, rng: random.Random, low: float, high: float) -> dict:
    item = dict(item)
    if "w" in item and rng.random() < 0.4:
        item["w"] = round(max(1.0, item["w"] * rng.uniform(low, high)), 2)
    return item


def compact_60(seed: int) -> list:
    """The 60% board (tests/layouts.py's), its rows turned, spaced and widened at random."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from layouts import ansi_60_rows
    rng = random.Random(seed)
    rows, y = [], 0.0
    for row in ansi_60_rows():
        y += 1.0 + (round(rng.uniform(0, 0.8), 2) if rng.random() < 0.3 else 0.0)
        turn = round(rng.uniform(-10, 10), 1) if rng.random() < 0.3 else 0
        new = [{"r": turn, "rx": 0, "ry": round(y - 1.0, 2),
                "x": round(rng.uniform(0, 1.0), 2) if turn or rng.random() < 0.4 else 0}]
        for item in row:
            if isinstance(item, dict):
                new.append(_widen(item, rng, 0.7, 1.5))
                continue
            if rng.random() < 0.12:
                new.append({"x": round(rng.uniform(0.1, 1.5), 2)})
            new.append(item)
        rows.append(new)
    return [_metadata(rng, f"fuzz-60-{seed}", (14, 21), (1.0, 4.0), (8, 35)), *rows]


def full_size_104(seed: int) -> list:
    """The ANSI 104 preset as downloaded, its keys widened and its gaps stretched at random."""
    base = json.loads((KLE / "ansi-104.json").read_text())
    meta, rows = (base[0], base[1:]) if isinstance(base[0], dict) else ({}, base)
    rng = random.Random(seed)
    out = []
    for row in rows:
        new = []
        for item in row:
            if isinstance(item, dict):
                item = _widen(item, rng, 0.8, 1.3)
                if "x" in item and rng.random() < 0.5:
                    item["x"] = round(item["x"] * rng.uniform(0.5, 2.0), 2)
                new.append(item)
                continue
            if rng.random() < 0.05:
                new.append({"x": round(rng.uniform(0.1, 0.8), 2)})
            new.append(item)
        out.append(new)
    return [{**meta, **_metadata(rng, f"fuzz-104-{seed}", (16.5, 19.5), (1.2, 4.0), (10, 30))}, *out]


BASES = {"60": compact_60, "104": full_size_104}


def accepted(path: Path, text: str, tilt: float) -> str | None:
    """None where typist takes the layout for this text and tilt, else the first line of its refusal."""
    from typist.drivers.sim import check_buildable
    from typist.keyboard import KeyboardError, check_reach, load_keyboard
    from typist.typewriter import TypingError, plan_strokes
    try:
        kb = load_keyboard(path)
        check_reach(kb)
        plan_strokes(kb, text)
        check_buildable(kb, tilt)
    except (KeyboardError, TypingError, ValueError) as e:
        return str(e)
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", choices=sorted(BASES), default="60")
    ap.add_argument("--from", dest="first", type=int, default=1000, help="the first generator seed")
    ap.add_argument("--layouts", type=int, default=20, help="how many accepted layouts to type on")
    ap.add_argument("--text", default=TEXT)
    ap.add_argument("--yaw-range", type=float, default=15.0)
    ap.add_argument("--faults", action="store_true", help="one fault each, drawn from the generator seed")
    ap.add_argument("--keep", type=Path, help="write the layouts here (default: a temporary folder)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="typist-fuzz-"))
    folder.mkdir(parents=True, exist_ok=True)
    runs, refused, seed = [], collections.Counter(), args.first
    while len(runs) < args.layouts:
        rng = random.Random(seed * 7919 + 1)
        tilt = round(rng.uniform(0, 10), 1) if rng.random() < 0.4 else 0.0
        path = folder / f"fuzz-{args.base}-{seed}.json"
        path.write_text(json.dumps(BASES[args.base](seed)))
        why = accepted(path, args.text, tilt)
        if why is None:
            extra = ["--randomize", f"--yaw-range={args.yaw_range:g}", f"--tilt={tilt:g}"]
            if args.faults:
                extra.append(f"--fault={rng.choice(FAULTS)}")
            runs.append((seed, path, extra))
        else:
            refused[why.split(": ")[-1][:60]] += 1
        seed += 1
    start = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(run, args.text, ["--keyboard-file", str(path)], path.name, 300 + s, extra)
                   for s, path, extra in runs]
        for (s, path, extra), fut in zip(runs, futures):
            row = fut.result()
            row.update(generator_seed=s, options=extra)
            rows.append(row)
            print(f"{path.name:22s} seed {row['seed']}: exact={row['exact']!s:5s} wpm={row['wpm']} "
                  f"corrections={row['corrections']} violations={row['safety']['violations']} "
                  f"{' '.join(extra[1:])}{'  stopped: ' + row['stopped'] if row.get('stopped') else ''}", flush=True)
    exact = sum(r["exact"] for r in rows)
    print(f"exact {exact}/{len(rows)}; safety-limit violations {sum(r['safety']['violations'] for r in rows)}; "
          f"generator seeds {args.first}..{seed - 1}, {sum(refused.values())} layouts refused "
          f"({', '.join(f'{n} {why!r}' for why, n in refused.most_common(3))}); layouts in {folder}; "
          f"wall {time.perf_counter() - start:.0f} s ({args.jobs} jobs)")
    if args.out:
        args.out.write_text(json.dumps({"rows": rows, "refused": dict(refused), "base": args.base,
                                        "first_seed": args.first, "text": args.text}, indent=1))


if __name__ == "__main__":
    main()
