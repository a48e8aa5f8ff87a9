"""How fast could this typing be under the same limits? A lower bound on a text's typing time, beside
what typist achieves on the same scene.

    python benchmarks/typing_bound.py --keyboards A E laptop-a --seeds 0 1 --randomize
    python benchmarks/typing_bound.py --seeds 0 1 2 3 4 --randomize --jobs 2 --baseline 8717e07
    python benchmarks/typing_bound.py --keyboards A B C D E --seeds 0 1 2 3 4 --randomize --tilt 6 --jobs 2

`--baseline REV` runs the same scenes with typist as it was at git revision REV (a temporary
worktree, that revision's own copy of this script) and prints the two side by side. (Copies before
commit ce1db7c leave out the Backspaces that erase calibration's keys, so a baseline older than that
times two strokes fewer.)

For each scene: `typist type`'s path (calibration with the defaults, then the text: first the
Backspaces that erase what calibration typed, 'a' and 'l', as `typist type` does), timed in simulated
seconds, and a bound for the same strokes (those Backspaces, then `Typewriter.plan`: which arm presses
which key) from the same key frame, the same IK and the same limits:
- a press: the finger from its hover height to actuation at the actuator's speed, then back out of the
  key tops before its arm may move (`motion.press_once`: the typing hover height + actuation down, to CLEAR_M up);
  it may set off before its arm comes to rest, as typing's does, but the finger is LANDING_M above the key
  tops at the earliest when the arm arrives;
- an arm's move between its consecutive keys, and to its first key from where it starts: from rest to
  rest, no faster than its largest joint change allows at the joints' speed and acceleration limits
  (bang-bang on that joint; the IK's solutions for the hover points, torso held);
- a capital's Shift: the other arm's press of it, a key-down before the key's, held until the key is
  down (through a run of capitals on one Shift) and only then let go (the same press's way up);
- key-downs in the text's order, one at a time; otherwise the arms are independent: the torso they
  share, the hands' spacing and settling are left out, and each can only add time. (Copies of this
  script before Shift was added, in December 2026, leave it out: their bounds are lower.)
The bound is the longest path through those constraints; its poses are typing's hover points as
calibration leaves them (over the rows calibration felt, and over the most the others may stand: on a
keyboard tilted with `--tilt`, its presses each start TYPING_HOVER_M over their own key's top).
Prints a row per scene and the means.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from revision import revision_tree

PANGRAM = "The quick brown fox jumps over the lazy dog."


def bound_seconds(driver, typewriter, strokes, downs: list | None = None) -> float:
    """The bound's time for `strokes`; `downs`, when given, gets each key-down's (time, key name)."""
    from typist.drivers.base import rest_to_rest
    from typist.motion import CLEAR_M, other
    from typist.typewriter import LANDING_M, TYPING_HOVER_M
    model = driver.model
    act = typewriter.act
    press_down = (TYPING_HOVER_M + act) / model.press_speed             # hover -> actuation
    landing = (LANDING_M + act) / model.press_speed                    # arm at rest -> actuation, at the soonest
    press_up = (act + CLEAR_M) / model.press_speed               # actuation -> clear of the key tops (above them)
    q0 = driver.joint_positions()
    q0 = {n: q0[n] for n in model.arm_joints}
    poses: dict[tuple[str, int], np.ndarray] = {}

    def pose(arm, key):
        if (arm, key.index) not in poses:
            sol = driver.ik.solve_or_raise({arm: typewriter.hover(key, arm)}, q0, lock_torso=True)
            poses[(arm, key.index)] = np.array([sol.q[j] for j in model.arms[arm].joints])
        return poses[(arm, key.index)]

    again = (CLEAR_M + act) / model.press_speed                     # clear of a key -> actuation, at the soonest
    # arm -> (when its finger may set off down, from how high, the pose it is at): both start where they
    # are, at rest, the fingers up at their hover height
    free_at = {arm: (0.0, press_down, np.array([q0[j] for j in model.arms[arm].joints])) for arm in model.arms}
    last_down = -np.inf
    held = None                 # (arm, Shift key index) held down since an earlier stroke

    def key_down(arm, key):
        nonlocal last_down
        here = pose(arm, key)
        clear, descent, before = free_at[arm]
        move = max(rest_to_rest(d, model.velocity_limit, model.acceleration_limit) for d in here - before)
        last_down = max(clear + move + landing, clear + descent, last_down + 1e-3)
        free_at[arm] = (last_down + press_up, again, here)
        if downs is not None:
            downs.append((last_down, key.name))

    for s in strokes:
        if s.shift is not None and held != (other(s.arm), s.shift.index):
            key_down(other(s.arm), s.shift)      # Shift first, with the other arm
            held = (other(s.arm), s.shift.index)
        elif s.shift is None:
            held = None
        key_down(s.arm, s.key)
        if held is not None:                     # Shift lets go once the key is down, not before
            shift_arm = held[0]
            free_at[shift_arm] = (last_down + press_up, again, free_at[shift_arm][2])
    return float(last_down)      # from the start of typing, as typing time is counted


def ready_to_type(keyboard: str, seed: int, randomize: bool, tilt: float = 0.0):
    """A simulated scene calibrated with the defaults, as `typist type` has it before the text: the
    driver, the robot's view of it and the typewriter (the computer showing what calibration typed)."""
    from typist.calibrate import calibrate
    from typist.drivers.robot_view import robot_view
    from typist.drivers.sim import open_sim
    from typist.editor import Editor
    from typist.keyboard import builtin_keyboard
    from typist.policies import get_policy
    from typist.typewriter import Typewriter
    kb = builtin_keyboard(keyboard)
    driver, _ = open_sim(kb, seed, randomize=randomize, tilt_deg=tilt)
    try:
        robot = robot_view(driver)
        cal = calibrate(robot, kb, get_policy("scripted"), save_camera=False)
        editor = Editor(kb)
        editor.feed(cal.events)             # the computer shows what calibration typed, as in `typist type`
        return driver, robot, Typewriter(robot, kb, cal.frame, editor, tops=cal.key_tops)
    except BaseException:
        driver.close()
        raise


def one(keyboard: str, seed: int, randomize: bool, text: str, tilt: float = 0.0) -> dict:
    from typist.drivers.base import DriverError
    from typist.kinematics import IKError
    from typist.typewriter import TypingAborted
    driver, robot, writer = ready_to_type(keyboard, seed, randomize, tilt)
    editor = writer.editor
    try:
        # The strokes typing makes, arms and all: calibration's keys erased, then the text.
        strokes = [writer.backspace] * len(editor.chars) + writer.plan(text)
        bound_downs: list = []
        bound = bound_seconds(robot, writer, strokes, bound_downs)
        t0 = driver.time()
        try:
            report = writer.type_text(text)
        except (TypingAborted, IKError, DriverError) as e:     # a row that says so, with what it typed
            return {"keyboard": keyboard, "seed": seed, "exact": False, "stopped": str(e),
                    "typed": getattr(e, "typed", writer.editor.text), "bound_seconds": round(bound, 3)}
        downs = [(ev.time - t0, ev.name) for ev in report.events if ev.down]
        wpm = lambda s: len(text) / 5 / (s / 60)
        return {"keyboard": keyboard, "seed": seed, "exact": report.exact, "seconds": round(report.sim_seconds, 3),
                "wrong_keystrokes": report.wrong_keystrokes, "corrections": report.corrections,
                "wpm": round(wpm(report.sim_seconds), 1), "bound_seconds": round(bound, 3),
                "bound_wpm": round(wpm(bound), 1), "ratio": round(report.sim_seconds / bound, 3),
                **{k: v for k, v in driver.safety.summary().items() if k.startswith("peak_joint")},
                # key-downs, (s from the start of typing, key), typing's and the bound's (--strokes)
                "downs": [(round(t, 4), k) for t, k in downs],
                "bound_downs": [(round(t, 4), k) for t, k in bound_downs]}
    finally:
        driver.close()


def run_rows(keyboards, seeds, randomize: bool, text: str, jobs: int, tilt: float = 0.0) -> list[dict]:
    scenes = [(kb, seed) for kb in keyboards for seed in seeds]
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        return list(pool.map(one, *zip(*scenes), [randomize] * len(scenes), [text] * len(scenes),
                             [tilt] * len(scenes)))


def baseline_rows(rev: str, keyboards, seeds, randomize: bool, text: str, jobs: int) -> list[dict]:
    """The same scenes at git revision `rev`, with that revision's own typist and benchmark script."""
    with tempfile.TemporaryDirectory() as tmp, revision_tree(rev) as tree:
        env = {**os.environ, "PYTHONPATH": str(tree)}
        chunks = [keyboards[i::jobs] for i in range(jobs) if keyboards[i::jobs]]
        procs = []
        for i, chunk in enumerate(chunks):
            cmd = [sys.executable, str(tree / "benchmarks" / "typing_bound.py"), "--keyboards", *chunk,
                   "--seeds", *map(str, seeds), "--text", text, "--out", str(Path(tmp) / f"{i}.json")]
            procs.append(subprocess.Popen(cmd + (["--randomize"] if randomize else []), cwd=tree, env=env,
                                          stdout=subprocess.DEVNULL))
        if any(p.wait() for p in procs):
            raise SystemExit(f"the baseline run at {rev} failed")
        rows = [r for i in range(len(chunks)) for r in json.loads((Path(tmp) / f"{i}.json").read_text())["rows"]]
    order = {(kb, seed): i for i, (kb, seed) in enumerate((k, s) for k in keyboards for s in seeds)}
    return sorted(rows, key=lambda r: order[(r["keyboard"], r["seed"])])


def stroke_table(row: dict) -> str:
    """Where a scene's time goes: each key-down's gap from the one before, typing's against the bound's,
    the strokes that lose most first."""
    if [k for _, k in row["downs"]] != [k for _, k in row["bound_downs"]]:
        return "    (typing's key-downs are not the bound's strokes: a retry or a wrong key; no table)"
    gaps = []
    previous = [(0.0, 0.0, "start")] + [(t, b, key) for (t, key), (b, _) in zip(row["downs"], row["bound_downs"])]
    for (t, key), (b, _), (t0, b0, key0) in zip(row["downs"], row["bound_downs"], previous):
        gaps.append((t - t0 - (b - b0), f"{key0}->{key}", t - t0, b - b0))
    worst = sorted(gaps, key=lambda g: -g[0])[:8]
    return "\n".join(f"    {name:18s} typing {t * 1000:6.0f} ms, bound {b * 1000:6.0f} ms, lost {lost * 1000:5.0f} ms"
                     for lost, name, t, b in worst)


def summary(rows: list[dict]) -> str:
    done = [r for r in rows if "stopped" not in r]       # the means are of the runs that finished
    if not done:
        return f"0/{len(rows)} exact: every run stopped"
    mean = lambda k: float(np.mean([r[k] for r in done]))
    stopped = f" ({len(rows) - len(done)} stopped, left out of the means)" if len(done) < len(rows) else ""
    return (f"{mean('wpm'):.1f} WPM against a bound of {mean('bound_wpm'):.1f} WPM ({mean('ratio'):.2f}x its time); "
            f"{sum(r['exact'] for r in rows)}/{len(rows)} exact{stopped}; peak joint speed / acceleration "
            f"{max(r['peak_joint_speed'] for r in done):.3f} / {max(r['peak_joint_accel'] for r in done):.3f} "
            "of the limits")


def too_thin(keyboards: list[str], tilt: float) -> list[str]:
    """The built-in keyboards the simulator cannot tilt `tilt` degrees."""
    from typist.drivers.sim import check_buildable
    from typist.keyboard import builtin_keyboard
    thin = []
    for name in keyboards:
        try:
            check_buildable(builtin_keyboard(name), tilt)
        except ValueError:
            thin.append(name)
    return thin


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keyboards", nargs="+", default=["A", "B", "C", "D", "E", "laptop-a", "laptop-b"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0])
    ap.add_argument("--randomize", action="store_true")
    ap.add_argument("--text", default=PANGRAM)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--baseline", metavar="REV", help="also run the same scenes at this git revision, side by side")
    ap.add_argument("--out", help="write the rows as JSON")
    ap.add_argument("--strokes", action="store_true",
                    help="per scene, the key-downs that lose most time against the bound")
    ap.add_argument("--tilt", type=float, default=0.0, metavar="DEG",
                    help="the keyboards up on their feet, their rows rising towards the back at this angle")
    args = ap.parse_args()
    if args.tilt and args.baseline:
        ap.error("--tilt and --baseline: an older revision's scenes have no tilt")
    if args.tilt:
        thin = too_thin(args.keyboards, args.tilt)
        if thin:
            ap.error(f"too thin for the simulator to tilt {args.tilt:g} deg: {' '.join(thin)} (leave them out of --keyboards)")
    start = time.perf_counter()
    before = None
    if args.baseline:
        before = baseline_rows(args.baseline, args.keyboards, args.seeds, args.randomize, args.text, args.jobs)
        print(f"baseline ({args.baseline}) done in {time.perf_counter() - start:.0f} s", flush=True)
    rows = run_rows(args.keyboards, args.seeds, args.randomize, args.text, args.jobs, args.tilt)
    for i, r in enumerate(rows):
        if "stopped" in r:
            print(f"{r['keyboard']:9s} seed {r['seed']}: STOPPED after {r['typed']!r}: {r['stopped']}")
            continue
        was = ("" if not before else "   before: STOPPED" if "stopped" in before[i] else
               f"   before: {'exact' if before[i]['exact'] else 'NOT exact'}, {before[i]['wpm']:5.1f} WPM, "
               f"bound {before[i]['bound_wpm']:5.1f}")
        print(f"{r['keyboard']:9s} seed {r['seed']}: {'exact' if r['exact'] else 'NOT exact'} "
              f"({r['wrong_keystrokes']} wrong, {r['corrections']} corrected), {r['wpm']:5.1f} WPM "
              f"({r['seconds']:.2f} s); bound {r['bound_wpm']:5.1f} WPM ({r['bound_seconds']:.2f} s); "
              f"{r['ratio']:.2f}x the bound; peaks {r['peak_joint_speed']:.2f} / {r['peak_joint_accel']:.2f}{was}")
        if args.strokes:
            print(stroke_table(r))
    if before:
        print(f"before ({args.baseline}): {summary(before)}")
        # The scenes and strokes are the same, so the bound is too, but an older script may time it
        # with less (see bound_seconds): both against today's.
        ratios = [b["seconds"] / r["bound_seconds"] for b, r in zip(before, rows) if "stopped" not in b]
        if ratios:
            print(f"before ({args.baseline}) against this bound: {np.mean(ratios):.2f}x its time "
                  f"({min(ratios):.2f}-{max(ratios):.2f})")
    print(f"{'now' if before else 'mean'}: {summary(rows)}; {time.perf_counter() - start:.0f} s with {args.jobs} jobs")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rows": rows, "baseline": before, "baseline_rev": args.baseline,
                       "randomize": args.randomize, "tilt_deg": args.tilt, "text": args.text}, f, indent=1)


if __name__ == "__main__":
    main()
