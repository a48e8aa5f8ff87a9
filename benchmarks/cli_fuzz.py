"""`typist type` through the CLI on inputs drawn at random, as users would give them: a keyboard (a
built-in or one of the KLE files given), a text with capitals, digits and punctuation, a scene seed,
options (`--randomize`, `--yaw-range`, `--tilt`, `--policy`) and at most one injected fault, all drawn
from one seed per run. Each run is a fresh process with its own TYPIST_HOME. Prints one JSON row per
run (`ok`: exit 0 and exact) and, at the end, a summary; a refusal (exit 2, one line) is a row too.

    python benchmarks/cli_fuzz.py --kle /path/to/kle/*.json --seeds 46000 50 --jobs 2
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import os
import random
import string
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from typist.keyboard import BUILTIN_NAMES, builtin_keyboard, load_keyboard  # noqa: E402

WORDS = "the robot types on any keyboard while cameras drift and desks shake quickly over lazy dogs".split()
POLICIES = ["hddpg", "fovea", "dql"]


def _words(rng: random.Random, most: int, kinds: list[tuple[float, Callable[[random.Random], str]]]) -> list[str]:
    """2 to `most` words, each of the first kind whose bound a uniform draw falls under (the last kind
    takes the rest): `kinds` is [(bound, make(rng) -> word), ...]."""
    words = []
    for _ in range(rng.randint(2, most)):
        r = rng.random()
        make = next((m for bound, m in kinds[:-1] if r < bound), kinds[-1][1])
        words.append(make(rng))
    return words


def text_for(rng: random.Random) -> str:
    return " ".join(_words(rng, 9, [
        (0.55, lambda g: g.choice(WORDS)),
        (0.7, lambda g: g.choice(WORDS).capitalize()),
        (0.8, lambda g: str(g.randint(0, 99999))),
        (0.9, lambda g: "".join(g.choice(string.punctuation) for _ in range(g.randint(1, 4)))),
        (1.0, lambda g: "".join(g.choice(string.ascii_letters + string.digits) for _ in range(g.randint(1, 6)))),
    ]))


def typed_text_for(rng: random.Random) -> str:
    """As a person types (`--texts typed`): what `text_for` draws, and the same key many times over:
    runs of spaces, doubled letters, words in capitals, repeated punctuation and digits, new lines, tabs."""
    parts = _words(rng, 7, [
        (0.3, lambda g: g.choice(WORDS)),
        (0.45, lambda g: g.choice(["coffee", "llama", "bookkeeper", "aa", "zz", "mississippi", "lull", "all", "kill"])),
        (0.55, lambda g: g.choice(WORDS).upper()),
        (0.7, lambda g: g.choice("!.-?,;0") * g.randint(2, 5)),
        (0.8, lambda g: str(g.randint(1, 9)) + "0" * g.randint(1, 5)),
        (1.0, lambda g: text_for(g).split(" ")[0]),
    ])
    out = parts[0]
    for w in parts[1:]:
        out += rng.choice([" ", " ", " ", "  ", "   ", "\n", "\t", " \n"]) + w
    return out


def draw(seed: int, files: list[str], texts: str = "words") -> tuple[list[str], list[str], str]:
    """One run's keyboard arguments, options and text."""
    rng = random.Random(seed)
    if rng.random() < 0.5 or not files:
        kb_args = ["--keyboard", rng.choice(list(BUILTIN_NAMES))]
        kb = builtin_keyboard(kb_args[1])
    else:
        f = rng.choice(files)
        kb_args, kb = ["--keyboard-file", f], load_keyboard(f)
    text = (typed_text_for if texts == "typed" else text_for)(rng)
    missing = set(kb.unsupported_chars(text))
    text = "".join(c for c in text if c not in missing).strip() or "abc"
    opts = ["--seed", str(rng.randint(70000, 79999))]
    if rng.random() < 0.85:
        opts.append("--randomize")
    opts += ["--yaw-range", str(rng.choice([5, 5, 10, 15]))]
    if rng.random() < 0.25:
        opts += ["--tilt", str(rng.choice([3, 6]))]
    if rng.random() < 0.2:
        opts += ["--policy", rng.choice(POLICIES)]
    if rng.random() < 0.5:
        n = rng.randint(0, len(text) - 1)
        key = rng.choice([c for c in text.lower() if c.isalnum()] or ["a"])
        opts += ["--fault", rng.choice([f"chatter:{key}", f"lose@{n}", f"late@{n}",
                                        f"bump@{n}:{rng.randint(2, 12)},{rng.randint(-3, 3)}",
                                        f"camera:frozen@{n}", f"camera:black@{n}", "lag:left", "lag:right"])]
    return kb_args, opts, text


def run(seed: int, files: list[str], texts: str = "words") -> dict:
    kb_args, opts, text = draw(seed, files, texts)
    with tempfile.TemporaryDirectory() as home:
        r = subprocess.run([sys.executable, "-m", "typist.cli", "type", *kb_args, *opts, "--json", "--", text],
                           cwd=ROOT, capture_output=True, text=True, timeout=1800,
                           env={**os.environ, "TYPIST_HOME": home, "PYTHONPATH": str(ROOT)})
    try:
        out = json.loads(r.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        out = {"error": r.stderr[-400:]}
    ok = r.returncode == 0 and out.get("exact") is True
    return {"seed": seed, "ok": ok, "rc": r.returncode, "keyboard": Path(kb_args[1]).name, "options": " ".join(opts),
            "text": text, "wpm": out.get("wpm"), "wrong": out.get("wrong_keystrokes"),
            "typed": None if ok else out.get("typed"), "error": None if ok else (out.get("error") or out.get("stopped")),
            "noticed": [f"{r['what']} (x{r['times']})" for r in out.get("recovered", [])]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kle", nargs="*", default=[], help="KLE layout files to draw from (beside the built-ins)")
    ap.add_argument("--seeds", nargs=2, type=int, default=[46000, 20], metavar=("FIRST", "COUNT"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--texts", choices=["words", "typed"], default="words",
                    help="words: stop 46's draws; typed: the same keys many times over, new lines, tabs")
    args = ap.parse_args()
    files = list(args.kle)          # in the order given: the draws depend on it
    seeds = range(args.seeds[0], args.seeds[0] + args.seeds[1])
    rows = []
    with cf.ThreadPoolExecutor(args.jobs) as pool:
        for row in pool.map(lambda s: run(s, files, args.texts), seeds):
            rows.append(row)
            print(json.dumps(row), flush=True)
    done = [r for r in rows if r["ok"]]
    refused = [r for r in rows if r["rc"] == 2]
    print(json.dumps({"runs": len(rows), "exact": len(done), "refused_in_one_line": len(refused),
                      "failed": len(rows) - len(done) - len(refused),
                      # what a run dealt with though nothing was injected: each is worth a look
                      "noticed_without_a_fault": sum(bool(r["noticed"]) and "--fault" not in r["options"] for r in rows),
                      "wpm": [min((r["wpm"] for r in done), default=None), max((r["wpm"] for r in done), default=None)]}))


if __name__ == "__main__":
    main()
