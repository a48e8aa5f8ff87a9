"""Put `typist bench --json` outputs of separate runs (e.g. one per policy) into one comparison.

    python benchmarks/bench_merge.py data/bench_a.json data/bench_b.json ... [--chart fig8.png] [--out all.json]

Prints the Table-4-like grid that `typist bench` prints for its own rows (our success per object and
policy, the paper's beside it) and, with --chart, the Fig. 8-like bar chart. Runs are merged only if
they used the same trials, seed, yaw range and looks.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from rich.console import Console

from typist.bench import PAPER, bench_chart, comparison_table, rows_table


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--chart", type=Path)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    payloads = [json.loads(p.read_text()) for p in args.runs]
    same = {(p["trials"], p["seed"], p["yaw_range_deg"], p["randomize"]) for p in payloads}
    if len(same) != 1:
        raise SystemExit(f"these runs differ in trials/seed/yaw/looks: {sorted(same)}")
    rows = [r for p in payloads for r in p["rows"]]
    first = payloads[0]
    console = Console()
    console.print(rows_table(rows, f"{first['trials']} trials per cell, seeds {first['seed']}..{first['seed'] + first['trials'] - 1}"
                                   f"{', randomised looks' if first['randomize'] else ', plain looks'}"))
    console.print(comparison_table(rows))
    if args.chart:
        bench_chart(rows, args.chart, title=f"{first['trials']} trials per bar"
                    f"{', randomised looks' if first['randomize'] else ''}")
    if args.out:
        args.out.write_text(json.dumps({**first, "rows": rows, "paper": PAPER,
                                        "seconds": round(sum(p["seconds"] for p in payloads), 2)}, indent=1))


if __name__ == "__main__":
    main()
