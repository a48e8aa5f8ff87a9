"""Long texts: thousands of characters of prose, code and symbols typed in one run, with the wall time
per character and the process's memory measured along the way, to show that neither grows with the
history (the key frame's refit, the typed-text checks and the simulator's records are all bounded).

    python benchmarks/long_text.py --chars 10000 --keyboards A laptop-a --jobs 2 --out long.json

The text is built from a fixed seed: paragraphs of prose, lines of Python-like code (brackets, operators,
quotes, indentation by spaces), and runs of every printable symbol the keyboard has.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import random
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

WORDS = ("the robot types each key it is asked to press and checks what the computer received before it "
         "moves on while the other arm gets ready for the next one a bumped desk a lost keystroke or a "
         "sticky switch must never leave a wrong character behind").split()
CODE = ["def press(arm, key):", "    return {'arm': arm, 'key': key}", "for i in range(10):",
        "    total += i * 2 - (i % 3)", "if x >= 0 and y != 1:", "    print(f\"{x}, {y}\")",
        "values = [a + b for a, b in zip(xs, ys)]", "# comment: 100% done; ready?"]
SYMBOLS = "~`!@#$%^&*()_+-={}[]|\\:;\"'<>,.?/"


def build_text(n: int, seed: int = 0) -> str:
    rng = random.Random(seed)
    parts, size = [], 0
    while size < n:
        kind = rng.random()
        if kind < 0.6:
            words = [rng.choice(WORDS) for _ in range(rng.randint(8, 20))]
            chunk = " ".join(words).capitalize() + rng.choice([".", "!", "?", ";"]) + "\n"
        elif kind < 0.9:
            chunk = "\n".join(rng.sample(CODE, 3)) + "\n"
        else:
            chunk = "".join(rng.sample(SYMBOLS, len(SYMBOLS))) + " 0123456789\n"
        parts.append(chunk)
        size += len(chunk)
    return "".join(parts)[:n]


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def run(keyboard: str, seed: int, chars: int) -> dict:
    from typist.calibrate import calibrate
    from typist.drivers.sim import open_sim
    from typist.editor import Editor
    from typist.keyboard import builtin_keyboard
    from typist.policies import get_policy
    from typist.typewriter import Typewriter
    kb = builtin_keyboard(keyboard)
    text = build_text(chars, seed)
    text = "".join(ch for ch in text if not kb.unsupported_chars(ch))      # what this keyboard can type
    driver, truth = open_sim(kb, seed, randomize=True)
    pol = get_policy("scripted")
    cal = calibrate(driver, kb, pol, pol.detector, save_camera=False)
    editor = Editor(kb)
    editor.feed(cal.events)
    marks = []          # (characters right, wall s, sim s, rss MB)
    start = time.perf_counter()

    def progress(typed: str) -> None:
        n = len(typed)
        if text.startswith(typed) and (not marks or n // 250 > marks[-1][0] // 250):
            marks.append((n, time.perf_counter() - start, driver.time(), rss_mb()))
    from typist.drivers.base import DriverError
    from typist.kinematics import IKError
    from typist.typewriter import TypingAborted
    stopped, report = None, None
    try:
        report = Typewriter(driver, kb, cal.frame, editor, tops=cal.key_tops).type_text(text, progress)
    except (TypingAborted, IKError, DriverError) as e:      # reported, with how far it got
        stopped = str(e)
    wall = time.perf_counter() - start
    progress(editor.text)
    driver.close()

    def per_char(a, b):
        (n0, w0, s0, _), (n1, w1, s1, _) = a, b
        return round(1000 * (w1 - w0) / max(n1 - n0, 1), 2), round(1000 * (s1 - s0) / max(n1 - n0, 1), 1)
    first = per_char(marks[0], marks[min(4, len(marks) - 1)])
    last = per_char(marks[max(0, len(marks) - 5)], marks[-1])
    right = len(editor.text) if text.startswith(editor.text) else None
    return {"keyboard": keyboard, "seed": seed, "chars": len(text), "exact": bool(report and report.exact),
            "stopped": stopped, "typed_right": right, "wpm": round(report.wpm, 1) if report else None,
            "keystrokes": editor.keystrokes, "corrections": report.corrections if report else None,
            "wrong": report.wrong_keystrokes if report else None,
            "wall_s": round(wall, 1), "wall_ms_per_char_first_1000": first[0], "wall_ms_per_char_last_1000": last[0],
            "sim_ms_per_char_first_1000": first[1], "sim_ms_per_char_last_1000": last[1],
            "rss_mb_start": round(marks[0][3], 1), "rss_mb_end": round(marks[-1][3], 1),
            "safety": driver.safety.summary(), "recovered": driver.incidents, "marks": marks}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chars", type=int, default=10000)
    ap.add_argument("--keyboards", nargs="*", default=["A", "laptop-a"])
    ap.add_argument("--seeds", nargs="*", type=int, default=[0])
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    runs = [(k, s) for k in args.keyboards for s in args.seeds]
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        rows = list(pool.map(run, *zip(*runs), [args.chars] * len(runs)))
    for r in rows:
        print(f"{r['keyboard']:9s} seed {r['seed']}: {r['chars']} chars exact={r['exact']} "
              f"{'stopped after ' + str(r['typed_right']) + ': ' + r['stopped'] + '; ' if r['stopped'] else ''}wpm={r['wpm']} "
              f"corrections={r['corrections']} wall {r['wall_s']} s; wall ms/char first 1000 "
              f"{r['wall_ms_per_char_first_1000']} last 1000 {r['wall_ms_per_char_last_1000']}; sim ms/char "
              f"{r['sim_ms_per_char_first_1000']} / {r['sim_ms_per_char_last_1000']}; RSS {r['rss_mb_start']} -> "
              f"{r['rss_mb_end']} MB; safety {r['safety']}")
    if args.out:
        args.out.write_text(json.dumps({"chars": args.chars, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
