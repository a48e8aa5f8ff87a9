"""The `typist` command line: calibrate, type, bench. Thin: it parses, calls the jobs, prints.

Every command takes --seed and --json (exactly one JSON object on stdout). Exit codes: 0 success,
1 the job ran but failed its goal, 2 bad input or configuration (reported before anything moves).
"""
from __future__ import annotations

import json
import os
import re
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

try:        # typer >= 0.26 vendors click
    from typer._click import exceptions as _click_errors
except ImportError:  # pragma: no cover - older typer on top of click
    from click import exceptions as _click_errors
ClickException, UsageError = _click_errors.ClickException, _click_errors.UsageError
NoSuchOption = _click_errors.NoSuchOption
# `typist` alone: click (>= 8.2) raises its help as a usage error
NoArgsIsHelpError = getattr(_click_errors, "NoArgsIsHelpError", ())

from .drivers.robot_view import robot_view
from .errors import InputError, check_output_file
from .keyboard import (BUILTIN_NAMES, NAMED_KEYS, Keyboard, KeyboardError, beyond_reach, builtin_keyboard, check_reach,
                       load_keyboard, reference_keys)
from .session import (Interrupted, RobotLink, dry_run_watch, lift_and_go_home, link_stats, robot_session, run_figures,
                      signals_stop_the_job)

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,          # click's plain help: readable at 80 columns (rich's boxes cut it)
                  help="A dual-arm THORMANG3 that types on any keyboard (PyBullet simulator by default).")
out = Console()
err = Console(stderr=True)


def _quiet(as_json: bool) -> bool:
    """Progress bars go to stderr, so they stay on with --json when a person is watching the terminal
    (a long --json bench was silent for half an hour); piped or logged stderr stays clean."""
    return as_json and not err.is_terminal


def _typing_line(already: str, text: str) -> str:
    """What typing is about to do, said before it starts: "typing 5 characters", and with --continue
    whose text parts from TEXT, what it erases first (only the part after what they share is kept)."""
    same = len(os.path.commonprefix([already, text]))
    left, erase = len(text) - same, len(already) - same

    def count(n: int) -> str:
        return f"{n} character{'' if n == 1 else 's'}"
    return f"typing {count(left)}" + (f" after erasing {count(erase)} that differ from TEXT" if erase else "")


def _dash_text_hint(e: Exception) -> str:
    """`typist type "-x"` reads -x as an option (click's rule, as every CLI's); a text that starts with
    a dash is given after `--`, which the bare "No such option" does not say."""
    ctx = getattr(e, "ctx", None)
    name = getattr(e, "option_name", "") or ""
    if isinstance(e, NoSuchOption) and ctx is not None and ctx.info_name == "type" and \
            not re.fullmatch(r"--[a-z][a-z-]+", name):         # (not a misspelt long option)
        return "; a TEXT that starts with '-' goes after '--' and the options: typist type [OPTIONS] -- TEXT"
    return ""


MAX_TEXT_CHARS = 100_000        # one run's text (100,000 characters are about 7 hours of typing)


class JobFailed(RuntimeError):
    """The job ran but failed its goal: exit 1 (its JSON, if any, was already printed)."""


class ExitWith(Exception):
    """Leave with this exit code (the report is already out)."""

    def __init__(self, code: int):
        super().__init__(code)
        self.code = code


def _faults(specs: list[str] | None, kb, robot: str, text_length: int | None = None) -> list:
    """The --fault specs, parsed and checked (exit 2 before anything moves when one is wrong)."""
    if not specs:
        return []
    from .drivers.sim_faults import FaultSpecError, parse_fault
    if robot != "sim":
        raise InputError("--fault injects faults into the simulator; it cannot be used with --robot thormang3")
    try:
        return [parse_fault(spec, kb, text_length) for spec in specs]
    except FaultSpecError as e:
        raise InputError(str(e)) from None


SeedOpt = Annotated[int, typer.Option("--seed", min=0,     # numpy's generators take no negative seed
                                       help="Seed of the scene (keyboard pose) and everything random.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object on stdout, nothing else.")]
KeyboardOpt = Annotated[Optional[str], typer.Option(
    "--keyboard", help=f"Built-in keyboard: {', '.join(BUILTIN_NAMES)} (after the paper's Table 3).")]
KeyboardFileOpt = Annotated[Optional[Path], typer.Option("--keyboard-file", help="Any keyboard-layout-editor JSON file.")]
PolicyOpt = Annotated[str, typer.Option("--policy", help="Reference-key policy: hddpg (the paper's, trained), ddpg, dql, hddpg-td3, fovea (typist's), any other trained agent in models/, or scripted (no learning).")]
YawOpt = Annotated[float, typer.Option("--yaw-range", help="Keyboard yaw range in degrees, +-, up to 15.")]
GuiOpt = Annotated[bool, typer.Option("--gui", help="Show the PyBullet window (needs a display).")]
RecordOpt = Annotated[Optional[Path], typer.Option("--record", help="Write a video of the run (FILE.mp4).")]
ViewOpt = Annotated[str, typer.Option("--view", help="Video view: overview or head (the robot's camera).")]
RobotOpt = Annotated[str, typer.Option("--robot", help="sim (PyBullet, default) or thormang3 (the real robot).")]
RosMasterOpt = Annotated[Optional[str], typer.Option("--ros-master", help="thormang3: the robot's ROS master URI (default $ROS_MASTER_URI).")]
KeyDevOpt = Annotated[Optional[str], typer.Option("--key-device", help="thormang3: the keyboard's /dev/input/eventN.")]
KeyTopicOpt = Annotated[Optional[str], typer.Option("--key-topic", help="thormang3: read keystrokes from this ROS topic instead (the framework emulator's: /typist/emulator/keyboard).")]
SpeedOpt = Annotated[float, typer.Option("--speed-scale", help="Every motion slower by this factor (0 < F <= 1), for first runs on hardware.")]
DryRunOpt = Annotated[Optional[float], typer.Option("--dry-run-mm", help="The fingertips never go lower than this many mm above the key tops: nothing is pressed.")]
DetectorOpt = Annotated[Optional[str], typer.Option("--detector", help="Keyboard detector for calibration: opencv (outline + layout), learned (models/detector.pt) or hybrid; default the policy's own (hybrid for the agents, opencv for scripted).")]
TiltOpt = Annotated[float, typer.Option("--tilt", help="Simulator: the keyboard up on its feet, its rows rising towards the back at this angle (degrees, 0 to 15).")]
RandomizeOpt = Annotated[bool, typer.Option("--randomize", help="Simulator: randomise light, colours (light keyboards too), the camera's mounting, the table's height, joint zero offsets, noise and blur.")]
CameraCalOpt = Annotated[bool, typer.Option("--camera-calibration/--no-camera-calibration", help="Measure the camera's mounting with the hands' markers, or reuse this setup's valid calibration (default); off: trust the drawing.")]
ClosedLoopOpt = Annotated[bool, typer.Option("--closed-loop/--no-closed-loop", help="Aim the reference presses by the fingertip the camera sees (default).")]
FaultOpt = Annotated[Optional[list[str]], typer.Option("--fault", help="Simulator: inject a fault (repeatable): bump@N:MM,DEG, dead:KEY, sticky:KEY, chatter:KEY, lose@N, late@N, camera:black@N, camera:frozen@N, camera:none@N, stall:ARM@N, lag:ARM (docs/faults.md).")]
RetriesOpt = Annotated[int, typer.Option("--retries", help="Keystroke-feedback presses per arm after a wrong or empty reference press (0: the paper's single attempt).")]


def _keyboard(name: str | None, path: Path | None) -> Keyboard:
    return _usable(_load_keyboard(name, path))


def _load_keyboard(name: str | None, path: Path | None) -> Keyboard:
    """The layout --keyboard NAME or --keyboard-file PATH gives (default built-in A), as read, unchecked."""
    if name and path:
        raise InputError("give --keyboard or --keyboard-file, not both")
    return load_keyboard(path) if path else builtin_keyboard(name or "A")


def _usable(kb: Keyboard) -> Keyboard:
    """`kb`, refused unless it has 'A' and 'L' (calibration presses them) and the arms reach every key."""
    reference_keys(kb)
    check_reach(kb)
    return kb


def _check_detector(detector: str) -> None:
    from .calibrate import DETECTORS
    if detector not in DETECTORS:
        raise InputError(f"--detector must be one of {', '.join(DETECTORS)}, not '{detector}'")
    if detector in ("learned", "hybrid"):
        from .calibrate import learned_detector
        from .model_files import ModelFileError
        try:
            learned_detector()
        except ModelFileError as e:
            raise InputError(str(e)) from None


_ESCAPES = {"n": "\n", "t": "\t", "\\": "\\"}


def _unescape(text: str) -> str:
    """TEXT with --escapes read; an escape it does not know is refused (a typo such as \\N or a lone \\ at the
    end would otherwise be typed as it stands)."""
    def one(m: re.Match) -> str:
        if m.group(1) not in _ESCAPES:
            shown = f"\\{m.group(1)} at character {m.start() + 1}" if m.group(1) else "a lone \\ at its end"
            raise InputError(f"--escapes knows \\n, \\t and \\\\ only; TEXT has {shown} (write \\\\ for a backslash)")
        return _ESCAPES[m.group(1)]
    return re.sub(r"\\(.?)", one, text, flags=re.S)


def _check_yaw(yaw: float) -> None:
    if not 0 <= yaw <= 15:
        raise InputError(f"--yaw-range must be between 0 and 15 degrees, not {yaw:g}")


def _check_buildable(kb: Keyboard, robot: str, tilt: float = 0.0) -> None:
    """--tilt, and whether the simulator can build the keyboard so (not one too thin for its keys' travel)."""
    if tilt and not 0 <= tilt <= 15:
        raise InputError(f"--tilt must be between 0 and 15 degrees, not {tilt:g}")
    if tilt and robot != "sim":
        raise InputError("--tilt is the simulator's: the real keyboard stands as it stands")
    if robot != "sim":
        return
    from .drivers.sim import check_buildable
    try:
        check_buildable(kb, tilt)
    except ValueError as e:
        raise InputError(str(e)) from None


_json_out = None      # where --json writes: the real stdout, kept apart from library noise


def _emit(as_json: bool, payload: dict) -> None:
    if as_json:
        stream = _json_out or sys.stdout
        stream.write(json.dumps(payload) + "\n")
        stream.flush()


class _StdoutForJsonOnly:
    """With --json, stdout carries one JSON object and nothing else; but C libraries print on file
    descriptor 1 (PyBullet's GUI does, a lot). So fd 1 is pointed at stderr while the command runs
    and the JSON goes to a duplicate of the real stdout."""

    def __enter__(self):
        global _json_out
        try:
            fd = sys.stdout.fileno()
        except (AttributeError, OSError, ValueError):     # captured (tests): nothing to protect
            return self
        sys.stdout.flush()
        self.saved = os.dup(fd)
        os.dup2(sys.stderr.fileno(), fd)
        _json_out = os.fdopen(os.dup(self.saved), "w")
        self.fd = fd
        return self

    def __exit__(self, *exc):
        global _json_out
        if _json_out is not None:
            _json_out.close()
            _json_out = None
            sys.stdout.flush()
            os.dup2(self.saved, self.fd)
            os.close(self.saved)


def _try_calibrate(driver, kb, policy, detector, camera=True, closed_loop=True, retries=2):
    """(calibration, None) or (None, why it failed). A keyboard that is not the layout it was said to
    be is a configuration error (exit 2), not a failed calibration."""
    from .calibrate import calibrate
    from .camera_calibration import CameraCalibrationError
    from .drivers.base import DriverError
    from .kinematics import IKError
    from .perception.keyboard_detector import DetectionError, LayoutMismatch
    try:
        cal = calibrate(driver, kb, policy, detector, camera=camera, closed_loop=closed_loop, retries=retries)
    except LayoutMismatch as e:
        raise InputError(str(e)) from None
    except CameraCalibrationError as e:
        return None, f"camera calibration failed: {e}"
    except (DetectionError, IKError, DriverError) as e:
        return None, f"calibration failed: {e}"
    if cal.camera is not None and cal.camera.stored == "stale":     # a log line (stderr), with --json too
        off = cal.camera.checked_px
        err.print("camera: this setup's stored calibration no longer fits ("
                  + ("its markers were not seen" if off is None else f"a marker {off:.1f} px from where it puts it")
                  + "; the camera or the joints have moved since): measured again", highlight=False, soft_wrap=True)
    if cal.camera is not None and cal.camera.not_kept:
        err.print(f"warning: camera calibration not kept for the next run: {cal.camera.not_kept} "
                  "(TYPIST_HOME sets where it is kept)", highlight=False, soft_wrap=True)
    return cal, None


def _switches(option: str, values: list[str] | None) -> list[bool]:
    """A repeatable on/off option's values, in order, once each (default: on)."""
    out = []
    for value in values or ["on"]:
        if value not in ("on", "off"):
            raise InputError(f"{option} takes on or off, not '{value}'")
        out.append(value == "on")
    return list(dict.fromkeys(out))


def _check_retries(retries: int) -> None:
    if not 0 <= retries <= 5:
        raise InputError(f"--retries must be between 0 and 5, not {retries}")


def _camera_payload(cal, driver, truth) -> dict | None:
    """The camera calibration used (None when the drawing was trusted), with its error against the
    simulator's truth where there is one."""
    if cal is None:
        return None
    from .scoring import camera_error
    err = camera_error(driver, truth) if truth is not None else {"mm": None, "deg": None}
    return {**cal.quality(), "error_mm": err["mm"], "error_deg": err["deg"]}


def _print_version(value: bool) -> None:
    if value:
        from . import __version__
        out.print(f"typist {__version__}", markup=False, highlight=False)
        raise typer.Exit()


@app.callback()
def _options(version: Annotated[bool, typer.Option("--version", callback=_print_version, is_eager=True,
                                                   help="Print typist's version and exit.")] = False) -> None:
    """A dual-arm THORMANG3 that types on any keyboard (PyBullet simulator by default)."""


@app.command("calibrate")
def calibrate_cmd(keyboard: KeyboardOpt = None, keyboard_file: KeyboardFileOpt = None, policy: PolicyOpt = "hddpg",
                  seed: SeedOpt = 0, yaw_range: YawOpt = 5.0, as_json: JsonOpt = False, gui: GuiOpt = False,
                  record: RecordOpt = None, view: ViewOpt = "overview", robot: RobotOpt = "sim",
                  ros_master: RosMasterOpt = None, key_device: KeyDevOpt = None,
             key_topic: KeyTopicOpt = None, speed_scale: SpeedOpt = 1.0, dry_run_mm: DryRunOpt = None,
                  detector: DetectorOpt = None, randomize: RandomizeOpt = False,
                  camera_calibration: CameraCalOpt = True, closed_loop: ClosedLoopOpt = True,
                  retries: RetriesOpt = 2, fault: FaultOpt = None, tilt: TiltOpt = 0.0) -> None:
    """Measure the camera and the table, find the keyboard, press 'A' (left arm) and 'L' (right arm), fit the key frame."""
    from .policies import get_policy
    from .scoring import frame_error, press_errors_mm
    kb = _keyboard(keyboard, keyboard_file)
    pol = get_policy(policy)
    _check_yaw(yaw_range)
    _check_retries(retries)
    detector = detector or pol.detector
    _check_detector(detector)
    faults = _faults(fault, kb, robot)
    _check_buildable(kb, robot, tilt)
    interrupted, arms = None, None
    with robot_session(robot, kb, seed, yaw_range, gui,
                  RobotLink(ros_master, key_device, key_topic, speed_scale, dry_run_mm), record, view,
                  randomize=randomize, faults=faults, count="keystrokes", tilt=tilt) as (driver, truth), \
            signals_stop_the_job(driver):
        injected = truth.faults if truth is not None else None
        robot = robot_view(driver)      # all that calibration gets: the Driver interface
        dry = dry_run_watch(driver, kb, dry_run_mm)
        try:
            if injected is not None:
                injected.reached(0)
            cal, stopped = _try_calibrate(robot, kb, pol, detector, camera_calibration, closed_loop, retries)
        except Interrupted as e:
            interrupted, cal, stopped = e, None, f"interrupted by {e.name}"
            arms = lift_and_go_home(robot)
        camera = _camera_payload(cal.camera, driver, truth) if cal is not None else None
        link = link_stats(driver)
        extra = run_figures(driver, injected)
        if dry is not None:
            extra["dry_run"] = dry.payload()
    if cal is None:
        _emit(as_json, {"success": False, "success_after_retries": False, "pressed": {"left": None, "right": None},
                        "error_mm": {"left": None, "right": None}, "frame_error": {"mm": None, "deg": None},
                        "policy": pol.name, "detector": detector, "keyboard": kb.name, "seed": seed,
                        **link, **extra, "stopped": stopped, **({"arms": arms} if arms else {})})
        if interrupted is not None:
            err.print(f"stopped early: {stopped}; arms {arms}", markup=False, highlight=False)
            raise ExitWith(128 + interrupted.signum)
        raise JobFailed(stopped)
    scored = truth is not None
    payload = {"success": cal.success, "success_after_retries": cal.success_after_retries,
               "retries": len(cal.retries), "pressed": cal.pressed,
               "error_mm": press_errors_mm(cal, truth, kb) if scored else {"left": None, "right": None},
               "frame_error": frame_error(cal, truth, kb) if scored else {"mm": None, "deg": None},
               "policy": pol.name, "detector": detector, "closed_loop": closed_loop, "camera": camera,
               "table_z_m": round(cal.table_z, 5), "keyboard": kb.name, "seed": seed,
               "sim_seconds": round(cal.sim_seconds, 3), "reason": cal.reason or None, **link, **extra}
    _emit(as_json, payload)
    if not as_json:
        # The title as lines of their own: a table's title wraps at the table's (narrow) width.
        out.print(f"calibration on {kb.name}")
        out.print(f"seed {seed}, policy {pol.name}, detector {detector}")
        t = Table()
        for col in ("arm", "wanted", "pressed", "error (mm)"):
            t.add_column(col)
        for arm, want in (("left", "a"), ("right", "l")):
            e = payload["error_mm"][arm]
            t.add_row(arm, want, str(cal.pressed[arm]), "-" if e is None else f"{e:.2f}")
        out.print(t)
        fe = payload["frame_error"]
        if camera is not None:
            out.print(f"camera: {camera['offset_mm']:.1f} mm / {camera['rotation_deg']:.2f} deg from its drawing, "
                      f"{camera['points']} sightings, {camera['rms_px']:.2f} px RMS")
            if scored:
                out.print(f"camera error: {camera['error_mm']} mm / {camera['error_deg']} deg (against the simulator's truth)")
        after = f" ({len(cal.retries)} retries: {'success' if cal.success_after_retries else 'still wrong'})" \
            if cal.retries else ""
        if dry is not None:
            out.print(dry.line(), markup=False, highlight=False, soft_wrap=True)
        else:
            out.print(f"key frame error: {fe['mm']} mm, {fe['deg']} deg; "
                      f"{'[green]success[/]' if cal.success else '[red]failed[/] (' + cal.reason + ')'}{after}")
        _print_noticed(payload["recovered"])
    if dry is not None:                     # a rehearsal succeeds when nothing was pressed
        if not dry.held:
            raise JobFailed("")
        return
    if not cal.success_after_retries:       # exit 0: a key frame from 'A' and 'L' (the paper's stricter
        raise JobFailed("")                 # success, first presses only and nothing else, is in the report)


def _print_noticed(recovered: list[dict]) -> None:
    """What the robot noticed and dealt with, a line each (the JSON's "recovered")."""
    for r in recovered:
        times = f" ({r['times']} times)" if r["times"] > 1 else ""
        out.print(f"  noticed at {r['sim_time_s']:.2f} s: {r['what']}{times}", markup=False, highlight=False,
                  soft_wrap=True)


@app.command("type")
def type_cmd(text: Annotated[str, typer.Argument(help="The text to type (printable ASCII; newline and tab where the keyboard has them); - reads it from standard input.")],
             keyboard: KeyboardOpt = None, keyboard_file: KeyboardFileOpt = None, policy: PolicyOpt = "scripted",
             seed: SeedOpt = 0, yaw_range: YawOpt = 5.0, as_json: JsonOpt = False, gui: GuiOpt = False,
             record: RecordOpt = None, view: ViewOpt = "overview", robot: RobotOpt = "sim",
             ros_master: RosMasterOpt = None, key_device: KeyDevOpt = None,
             key_topic: KeyTopicOpt = None, speed_scale: SpeedOpt = 1.0, dry_run_mm: DryRunOpt = None,
             escapes: Annotated[bool, typer.Option("--escapes", help="Read \\n, \\t and \\\\ in TEXT as newline, tab, backslash; any other escape is refused (--continue is taken as it stands: the computer's text).")] = False,
             detector: DetectorOpt = None, randomize: RandomizeOpt = False,
             camera_calibration: CameraCalOpt = True, closed_loop: ClosedLoopOpt = True,
             retries: RetriesOpt = 2, fault: FaultOpt = None, tilt: TiltOpt = 0.0,
             continue_from: Annotated[Optional[str], typer.Option("--continue", help="What the computer's text already shows (the \"typed\" of a run that stopped): typing goes on from there.")] = None) -> None:
    """Calibrate, then type TEXT, checking every keystroke; reports what the computer received."""
    from .drivers.base import DriverError
    from .editor import Editor
    from .kinematics import IKError
    from .policies import get_policy
    from .typewriter import Typewriter, TypingAborted, plan_strokes
    if text == "-":     # a file's line ends as Windows or old Macs write them are newlines (Enter),
        # and the byte-order mark a Windows editor starts a file with is no character of its text
        raw = sys.stdin.buffer.read()
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise InputError(f"standard input is not UTF-8 text (byte 0x{raw[e.start]:02x} at {e.start})") from None
        text = text.removeprefix("\ufeff").replace("\r\n", "\n").replace("\r", "\n")
    if escapes:
        text = _unescape(text)
    if not text:
        raise InputError("nothing to type: TEXT is empty")
    if len(text) > MAX_TEXT_CHARS:
        raise InputError(f"TEXT is {len(text)} characters long; typist types at most {MAX_TEXT_CHARS} in one run "
                         "(split it, and use --continue)")
    kb = _keyboard(keyboard, keyboard_file)
    plan_strokes(kb, text)              # characters the keyboard cannot type: error before moving
    already = continue_from or ""
    if len(already) > len(text) or any(ord(c) < 32 and c not in "\n\t" for c in already):
        raise InputError("--continue must be what the computer shows of TEXT so far (no longer than TEXT, "
                         "no control characters)")
    pol = get_policy(policy)
    _check_yaw(yaw_range)
    _check_retries(retries)
    detector = detector or pol.detector
    _check_detector(detector)
    faults = _faults(fault, kb, robot, len(text))
    _check_buildable(kb, robot, tilt)
    editor = Editor(kb, already)
    writer, report, cal, arms = None, None, None, None
    stopped, interrupted = None, None
    start_wall = time.perf_counter()
    with robot_session(robot, kb, seed, yaw_range, gui,
                  RobotLink(ros_master, key_device, key_topic, speed_scale, dry_run_mm), record, view,
                  caption=lambda: editor.text, randomize=randomize, faults=faults, tilt=tilt) as (driver, truth), \
            signals_stop_the_job(driver):
        injected = truth.faults if truth is not None else None
        robot = robot_view(driver)      # all that calibration and typing get: the Driver interface
        dry = dry_run_watch(driver, kb, dry_run_mm)
        caps_at_start = bool(robot.caps_lock_on())      # the real keyboard's light, where it tells
        editor.caps_lock = editor.caps_lock_at_start = caps_at_start
        typing_from = len(driver.key_log)
        try:
            if injected is not None:
                injected.reached(0)
            cal, stopped = _try_calibrate(robot, kb, pol, detector, camera_calibration, closed_loop, retries)
            if cal is not None:
                editor.feed(cal.events)
                if dry is not None:     # nothing pressed, so no key frame: the rehearsal ends here
                    stopped = dry.line() + "; typing needs the reference presses, so nothing was typed"
                elif cal.frame is None:
                    stopped = f"calibration failed: {cal.reason}"
            typing_from = len(driver.key_log)
            if stopped is None:
                from .calibrate import look_again
                writer = Typewriter(robot, kb, cal.frame, editor, keep=len(already),
                                    look_again=lambda: look_again(robot, kb, detector), tops=cal.key_tops)
                # One line on stderr (with --json too: a log, not output) saying the typing has begun.
                err.print(f"calibrated; {_typing_line(already, text)}", highlight=False)

                def progress(typed: str) -> None:
                    right = text.startswith(typed)
                    bar.update(task, completed=len(typed) if right else 0)
                    if right and injected is not None:
                        injected.reached(len(typed))
                with Progress(TextColumn("typing"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                              console=err, transient=True, disable=_quiet(as_json)) as bar:
                    task = bar.add_task("typing", total=len(text))
                    try:
                        report = writer.type_text(text, progress=progress)
                    except (TypingAborted, IKError, DriverError) as e:
                        stopped = str(e)
        except Interrupted as e:
            interrupted, stopped = e, f"interrupted by {e.name}"
        if report is None:      # what the computer got is the keyboard's whole report, including keys
            try:                # a press saw just before the fault stopped it
                driver.final_keystrokes()
            except (DriverError, KeyboardInterrupt):
                pass
            editor = Editor(kb, already, caps_at_start)
            editor.feed((cal.events if cal is not None else []) + driver.key_log[typing_from:])
        if interrupted is not None:
            arms = lift_and_go_home(robot)
        link = link_stats(driver)
        extra = run_figures(driver, injected)
        if dry is not None:
            extra["dry_run"] = dry.payload()
        camera = _camera_payload(cal.camera, driver, truth) if cal is not None else None
    # Calibration as it went: the paper's first-press success, and the presses keystroke feedback added.
    reference = {"policy": pol.name, "reference_success": bool(cal is not None and cal.success),
                 "retries": len(cal.retries) if cal is not None else 0,
                 "camera": camera}
    if report is None:      # stopped early: report what the computer received so far
        payload = {"text": text, "typed": editor.text, "exact": False, "keystrokes": editor.keystrokes,
                   "wrong_keystrokes": writer.wrong if writer else 0,
                   "corrections": writer.corrections if writer else 0, "sim_seconds": None,
                   "wpm": None, "keyboard": kb.name, "seed": seed, **reference, **link, **extra, "stopped": stopped}
        if arms is not None:
            payload["arms"] = arms
    else:
        payload = {"text": text, "typed": report.typed, "exact": report.exact, "keystrokes": report.keystrokes,
                   "wrong_keystrokes": report.wrong_keystrokes, "corrections": report.corrections,
                   "sim_seconds": round(report.sim_seconds, 3), "wpm": round(report.wpm, 1),
                   "keyboard": kb.name, "seed": seed, **reference, **link, **extra}
    _emit(as_json, payload)
    if not as_json:
        out.print(f"typed: {payload['typed']!r}", markup=False, highlight=False, soft_wrap=True)
        _print_noticed(payload["recovered"])
        if report is not None:
            out.print(f"{'[green]exact[/]' if report.exact else '[red]not exact[/]'}: {report.keystrokes} keystrokes, "
                      f"{report.wrong_keystrokes} wrong, {report.corrections} corrected; "
                      f"{report.sim_seconds:.2f} s simulated = {report.wpm:.1f} WPM "
                      f"(wall {time.perf_counter() - start_wall:.1f} s){'; video: ' + str(record) if record else ''}",
                      soft_wrap=True)        # one line however narrow the terminal: a log keeps it whole
        elif dry is not None and interrupted is None and cal is not None:
            out.print(stopped, markup=False, highlight=False, soft_wrap=True)
        else:
            out.print(f"[red]stopped early[/]: {stopped}" + (f"; arms {arms}" if arms else ""), soft_wrap=True)
    if interrupted is not None:
        raise ExitWith(128 + interrupted.signum)
    if dry is not None and cal is not None:     # a rehearsal succeeds when nothing was pressed
        if not dry.held:
            raise JobFailed("")
        return
    if report is None or not report.exact:
        raise JobFailed("")


def _bench_row_line(row: dict, done: int, total: int, elapsed_s: float) -> str:
    """One finished bench row as a progress line (stderr), e.g. for a bench logged to a file."""
    switches = "".join(f", {name} off" for name, on in (("camera calibration", row["camera_calibration"]),
                                                         ("closed loop", row["closed_loop"])) if not on)
    error = f"{row['mean_error_mm']:.2f} mm" if row["mean_error_mm"] is not None else "no press"
    return (f"row {done}/{total} {row['keyboard']} / {row['policy']} / {row['detector']}{switches}: "
            f"{row['successes']}/{row['trials']} first press, {error}; {elapsed_s:.0f} s so far")


DEFAULT_JOBS_MAX = 8       # bench's default worker processes at most (each holds its own simulator and networks)


@app.command("bench")
def bench_cmd(keyboard: Annotated[Optional[list[str]], typer.Option("--keyboard", help="Built-in keyboard (repeatable; default all seven).")] = None,
              keyboard_file: Annotated[Optional[list[Path]], typer.Option("--keyboard-file", help="KLE file (repeatable).")] = None,
              policy: Annotated[Optional[list[str]], typer.Option("--policy", help="Policy (repeatable; default the paper's three agents and scripted).")] = None,
              trials: Annotated[int, typer.Option("--trials", help="Calibration trials per keyboard and policy.")] = 60,
              seed: SeedOpt = 0, yaw_range: YawOpt = 5.0, as_json: JsonOpt = False,
              jobs: Annotated[Optional[int], typer.Option("--jobs", help=f"Processes running trials in parallel (default one per core, at most {DEFAULT_JOBS_MAX} and no more than --trials; 1: in this process).")] = None,
              detector: Annotated[Optional[list[str]], typer.Option("--detector", help="Keyboard detector (repeatable; default each policy's own: hybrid for the agents, opencv for scripted).")] = None,
              randomize: RandomizeOpt = False,
              camera_calibration: Annotated[Optional[list[str]], typer.Option("--camera-calibration", help="on (default) or off: self-calibrate the camera in every trial, or trust its drawing (repeatable: a row for each).")] = None,
              closed_loop: Annotated[Optional[list[str]], typer.Option("--closed-loop", help="on (default) or off: aim the reference presses by the fingertip the camera sees (repeatable).")] = None,
              chart: Annotated[Optional[Path], typer.Option("--chart", help="Write a bar chart of success per keyboard and policy (FILE.png, like the paper's Fig. 8).")] = None,
              fault: FaultOpt = None,
              ray: Annotated[bool, typer.Option("--ray", help="Run the trials on Ray: the cluster at RAY_ADDRESS if set, else a local Ray with --jobs workers (all cores if --jobs is 1). Needs the 'ray' extra.")] = False) -> None:
    """Calibration success rate and press error per keyboard and policy (trial i uses seed + i)."""
    from .bench import PAPER, bench_chart, bench_row, comparison_table, rows_table
    from .policies import LEARNED, SCRIPTED, get_policy
    if trials <= 0:
        raise InputError(f"--trials must be a positive number, not {trials}")
    from .scaleout import ScaleOutError, trial_pool, usable_cores
    if jobs is not None and jobs <= 0:
        raise InputError(f"--jobs must be a positive number, not {jobs}")
    if jobs is None:    # a bench is hundreds of independent trials: a laptop's cores, not one of them
        jobs = 1 if ray else min(usable_cores(), DEFAULT_JOBS_MAX, trials)
    _check_yaw(yaw_range)
    kbs = [(name, _usable(builtin_keyboard(name)))
           for name in (keyboard or ([] if keyboard_file else list(BUILTIN_NAMES)))]
    kbs += [(str(p), _usable(load_keyboard(p))) for p in (keyboard_file or [])]
    for _, kb in kbs:
        _check_buildable(kb, "sim")
        _faults(fault, kb, "sim")          # every spec valid for every keyboard, before any trial runs
    if chart is not None:     # before an hour of trials, not after them
        check_output_file(chart, "--chart", ".png")
    policies = [get_policy(p).name for p in (policy or [*LEARNED, *SCRIPTED])]
    cameras = _switches("--camera-calibration", camera_calibration)
    loops = _switches("--closed-loop", closed_loop)
    detectors = detector or [None]
    for name in detectors:
        if name is not None:
            _check_detector(name)
    rows = []
    start = time.perf_counter()
    import itertools

    try:
        pool_cm = trial_pool(jobs, ray)
    except ScaleOutError as e:
        raise InputError(str(e)) from None
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=err, transient=True, disable=_quiet(as_json)) as progress, pool_cm as pool:
        row_count = len(kbs) * len(policies) * len(detectors) * len(cameras) * len(loops)
        task = progress.add_task("bench", total=row_count * trials)
        for label, kb in kbs:
            for pol, det, cam, loop in itertools.product(policies, detectors, cameras, loops):
                det = det or get_policy(pol).detector
                progress.update(task, description=f"{label} / {pol} / {det}")
                rows.append(bench_row(kb, label, pol, trials, seed, yaw_range, on_trial=lambda: progress.advance(task),
                                      pool=pool, detector=det, randomize=randomize, camera=cam, closed_loop=loop,
                                      faults=tuple(fault or ())))
                if not _quiet(as_json):     # a line per row: the bar alone shows nothing in a log file until the end
                    progress.console.print(_bench_row_line(rows[-1].as_dict(), len(rows), row_count,
                                                           time.perf_counter() - start), highlight=False)
    total = time.perf_counter() - start
    payload = {"rows": [r.as_dict() for r in rows], "seed": seed, "trials": trials, "yaw_range_deg": yaw_range,
               "randomize": randomize, "faults": list(fault or []), "jobs": jobs, "ray": ray, "seconds": round(total, 2),
               "paper": PAPER}
    count = f"{trials} trial{'s' * (trials != 1)}"
    seeds = f"seed {seed}" if trials == 1 else f"seeds {seed}..{seed + trials - 1}"
    if chart is not None:
        try:
            bench_chart(payload["rows"], chart, title=f"{count} per bar, {seeds}"
                        f"{', randomised looks' if randomize else ''}")
            payload["chart"] = str(chart)
        except OSError as e:    # an hour's rows are no less measured for a chart that could not be written
            err.print(f"warning: chart not written ({e})", highlight=False)
            payload["chart"] = None
    _emit(as_json, payload)
    if not as_json:
        out.print(rows_table(payload["rows"], f"calibration bench: {count} each, {seeds}, "
                                              f"yaw +-{yaw_range:g} deg{', randomised looks' if randomize else ''}"))
        out.print(comparison_table(payload["rows"]))
        out.print(f"bench took {total:.1f} s{'; chart: ' + str(chart) if chart else ''}")


@app.command("dataset")
def dataset_cmd(out_file: Annotated[Path, typer.Option("--out", help="Where to write the frames (FILE.npz).")],
                frames: Annotated[int, typer.Option("--frames", help="How many frames.")] = 2100,
                keyboard: Annotated[Optional[list[str]], typer.Option("--keyboard", help="Built-in keyboard (repeatable; default all seven).")] = None,
                randomize: Annotated[bool, typer.Option("--randomize/--no-randomize", help="Domain randomisation of light, colours, camera mounting, noise, blur.")] = True,
                seed: SeedOpt = 0, yaw_range: YawOpt = 5.0, as_json: JsonOpt = False) -> None:
    """Write labelled head-camera frames (boxes, keyboard pose, true 'A'/'L') for the detector and CAE."""
    from .perception.dataset import generate
    if frames <= 0:
        raise InputError(f"--frames must be a positive number, not {frames}")
    if out_file.suffix != ".npz":
        raise InputError(f"--out must be a .npz file, not '{out_file}'")
    _check_yaw(yaw_range)
    kbs = {n: builtin_keyboard(n) for n in (keyboard or BUILTIN_NAMES)}
    start = time.perf_counter()
    with Progress(TextColumn("frames"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), console=err,
                  transient=True, disable=_quiet(as_json)) as progress:
        task = progress.add_task("frames", total=frames)
        data = generate(kbs, frames, seed, randomize, yaw_range_deg=yaw_range,
                        progress=lambda n: progress.update(task, completed=n))
    out_file.parent.mkdir(parents=True, exist_ok=True)
    data.save(out_file)
    payload = {"out": str(out_file), "frames": len(data), "keyboards": list(kbs),
               "randomize": randomize, "hands_visible": data.present[:, 1:].mean(0).round(3).tolist(),
               "seconds": round(time.perf_counter() - start, 1), "seed": seed}
    _emit(as_json, payload)
    if not as_json:
        out.print(f"wrote {len(data)} frames to {out_file} in {payload['seconds']} s "
                  f"(hands visible: left {payload['hands_visible'][0]:.0%}, right {payload['hands_visible'][1]:.0%})")


PERCEPTION_MODELS = ("detector", "cae")


def _agent_names() -> tuple[str, ...]:
    from .learning.config import ALGOS
    return ALGOS


@app.command("train")
def train_cmd(algo: Annotated[str, typer.Option("--algo", help="What to train: detector, cae (from frames) or an agent in the environment: hddpg, ddpg, dql (the paper's), hddpg-td3 (with TD3's remedy), fovea (typist's), fovea-rl, fovea-cal, hddpg-ac, hddpg-fine (experiments).")],
              data: Annotated[Optional[Path], typer.Option("--data", help="detector/cae: training frames (from `typist dataset`).")] = None,
              val: Annotated[Optional[Path], typer.Option("--val", help="detector/cae: held-out frames for the figures.")] = None,
              epochs: Annotated[int, typer.Option("--epochs", help="detector/cae: passes over the training frames.")] = 30,
              episodes: Annotated[Optional[int], typer.Option("--episodes", help="Agents: training episodes (default: the config's).")] = None,
              resume: Annotated[bool, typer.Option("--resume", help="Agents: go on from the last checkpoint beside --out.")] = False,
              config: Annotated[Optional[Path], typer.Option("--config", help="Agents: a yaml overriding settings of learning/configs/ALGO.yaml.")] = None,
              out_file: Annotated[Optional[Path], typer.Option("--out", help="Model file (default models/ALGO.pt).")] = None,
              force: Annotated[bool, typer.Option("--force", help="Replace a model already in models/ (a shipped model, with the logs its card cites).")] = False,
              seed: SeedOpt = 0, as_json: JsonOpt = False,
              jobs: Annotated[int, typer.Option("--jobs", help="Agents: processes running the held-out evaluations' episodes in parallel.")] = 1,
              ray: Annotated[bool, typer.Option("--ray", help="Agents: run the held-out evaluations' episodes on Ray: the cluster at RAY_ADDRESS if set, else a local Ray with --jobs workers (all cores if --jobs is 1). Needs the 'ray' extra.")] = False) -> None:
    """Train a model: the detector or the CAE on dataset frames, or a reference-key agent in the environment."""
    if jobs <= 0:
        raise InputError(f"--jobs must be a positive number, not {jobs}")
    if algo not in PERCEPTION_MODELS:
        return _train_agent(algo, episodes, resume, config, out_file, seed, as_json, jobs, ray, force)
    if data is None or val is None:
        raise InputError(f"--algo {algo} needs --data and --val (frames from `typist dataset`)")
    if epochs <= 0:
        raise InputError(f"--epochs must be a positive number, not {epochs}")
    for path in (data, val):
        if not path.is_file():
            raise InputError(f"frames file {path} not found (write one with `typist dataset`)")
    from .model_files import model_path
    out_file = out_file or model_path(f"{algo}.pt")
    _check_replaceable(out_file, force)
    import torch

    from .perception.dataset import FrameSet
    try:
        train_set, val_set = FrameSet.load(data), FrameSet.load(val)
    except (OSError, ValueError, KeyError) as e:
        raise InputError(f"cannot read the frames: {e}") from None
    command = "typist " + " ".join(sys.argv[1:])
    start = time.perf_counter()
    log = (lambda row: None) if as_json else (lambda row: err.print(
        ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items())))
    meta = {"command": command, "seed": seed, "epochs": epochs, "train_frames": len(train_set),
            "val_frames": len(val_set), "torch_threads": torch.get_num_threads()}
    if algo == "detector":
        from .perception.detector import train_detector
        from .perception.evaluate import evaluate_detector
        from .robot_model import load_robot
        model, history = train_detector(train_set, val_set, epochs, seed, log=log)
        meta["train_seconds"] = round(time.perf_counter() - start, 1)
        figures = {"per_keyboard": evaluate_detector(model, val_set, load_robot().table_z)}
    else:
        from .perception.cae import reconstruction_error, train_cae
        model, history = train_cae(train_set, val_set, epochs, seed, log=log)
        meta["train_seconds"] = round(time.perf_counter() - start, 1)
        figures = {"val": reconstruction_error(model, val_set), "train": reconstruction_error(model, train_set)}
    model.save(out_file, {**meta, "figures": json.dumps(figures)})
    report = {**meta, "algo": algo, "out": str(out_file), "figures": figures, "history": history}
    out_file.with_suffix(".json").write_text(json.dumps(report, indent=1) + "\n")
    _emit(as_json, report)
    if not as_json:
        out.print(f"wrote {out_file} ({meta['train_seconds']} s); figures in {out_file.with_suffix('.json')}")
        if algo == "detector":
            t = Table(title="detector on held-out frames")
            for col in ("keyboard", "frames", "IoU mean", "IoU>=0.9", "IoU>=0.9, arms home", "hand recall",
                        "Eq.7 A/L (mm)", "fit A/L (mm)"):
                t.add_column(col)
            for r in figures["per_keyboard"]:
                e7, fit = r["eq7_detected_mm"], r["fit_detected_mm"]
                t.add_row(r["keyboard"], str(r["frames"]), f"{r['iou_mean']:.3f}", f"{r['iou_at_least_0.9']:.1%}",
                          f"{r['home_iou_at_least_0.9']:.1%}", f"{r['hand_recall']:.1%}",
                          f"{e7['A']:.1f} / {e7['L']:.1f}", f"{fit['A']:.1f} / {fit['L']:.1f}")
            out.print(t)
        else:
            out.print(f"reconstruction on held-out frames: MSE {figures['val']['mse']:.5f}, "
                      f"PSNR {figures['val']['psnr_db']:.2f} dB")


def _check_replaceable(out_file: Path, force: bool, resume: bool = False) -> None:
    """A model already in models/ (shipped: `typist calibrate` and `type` load it, its card cites the
    logs beside it) is replaced only when asked to (--force), or continued (--resume)."""
    from .model_files import MODELS_DIR
    if out_file.exists() and not (force or resume) and out_file.resolve().is_relative_to(MODELS_DIR.resolve()):
        raise InputError(f"{out_file} exists (a shipped model, the logs its card cites beside it): "
                         "--out FILE trains into another file, --force replaces it")


def _figure_prefix(out_file: Path) -> str:
    """How a run's training curves are named: in models/, the figures the cards cite (training_*.png)
    are redrawn only for a model with a card (a shipped one, replaced or resumed); a new model there
    draws its own, NAME_training_*.png."""
    from .model_files import MODELS_DIR
    shipped = out_file.with_suffix(".md").exists()
    return "" if shipped or not out_file.resolve().parent == MODELS_DIR.resolve() else f"{out_file.stem}_"


def _train_agent(algo, episodes, resume, config, out_file, seed, as_json, jobs=1, ray=False, force=False) -> None:
    """`typist train --algo AGENT` (any config in learning/configs/): episodes in the environment, a progress
    bar, the log, the model."""
    if algo not in _agent_names():
        raise InputError(f"--algo must be one of {', '.join(PERCEPTION_MODELS + _agent_names())}, not '{algo}'")
    from .learning.config import ConfigError, load_config
    try:
        cfg = load_config(algo, config)
    except ConfigError as e:
        raise InputError(str(e)) from None
    episodes = cfg["episodes"] if episodes is None else episodes
    if episodes <= 0:
        raise InputError(f"--episodes must be a positive number, not {episodes}")
    from .model_files import model_path
    out_file = out_file or model_path(f"{algo}.pt")
    _check_replaceable(out_file, force, resume)
    ckpt = out_file.with_suffix(".ckpt") / "state.pt"
    if resume and not ckpt.is_file():
        raise InputError(f"--resume: no checkpoint at {ckpt} (train without --resume first)")
    import numpy as np

    from .learning.plots import plot_training
    from .learning.train import describe_test, train
    from .scaleout import ScaleOutError, trial_pool
    try:
        pool_cm = trial_pool(jobs, ray)
    except ScaleOutError as e:
        raise InputError(str(e)) from None
    command = "typist " + " ".join(sys.argv[1:])
    recent: list[dict] = []
    with Progress(TextColumn(f"training {algo}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[stats]}"),
                  TimeElapsedColumn(), console=err, disable=_quiet(as_json)) as bar:
        task = bar.add_task("train", total=episodes, stats="")

        def on_episode(row):
            recent.append(row)
            del recent[:-100]
            ev = row.get("eval")
            last = f" | held-out {ev['success_rate']:.1%}" if ev else ""
            stats = (f"last 100: success {np.mean([r['success'] for r in recent]):.0%}, "
                     f"reward {np.mean([r['reward'] for r in recent]):.1f}, noise {row['noise']:.3f}{last}")
            if ev:
                bar.console.print(f"episode {row['episode']}: held-out success {ev['success_rate']:.1%}, "
                                  f"press error {ev['mean_error_mm'] or float('nan'):.2f} mm", highlight=False)
            bar.update(task, completed=row["episode"], stats=stats)

        def on_test_start(scenes):
            hints = (["--jobs N spreads it over N processes"] if jobs == 1 and not ray else []) + \
                ["test_per_keyboard: 0 in a --config file skips it"]
            ceiling = ", each followed by the true-key policy from the same start (the ceiling)"
            bar.console.print(f"testing the kept weights on {scenes} fresh scenes"
                              + (ceiling if cfg.get("test_ceiling", True) else "")
                              + "; " + ", ".join(hints), highlight=False)
        with pool_cm as pool:
            result = train(algo, episodes, seed, out_file, resume, config, command, on_episode, eval_pool=pool,
                           on_test_start=on_test_start)
    try:
        plots = plot_training(out_file.parent, prefix=_figure_prefix(out_file))
    except Exception as e:      # the model and its logs are saved: a chart is no reason to lose the run's summary
        err.print(f"warning: training curves not drawn in {out_file.parent} ({type(e).__name__}: {e})",
                  highlight=False)
        plots = []
    payload = {"algo": algo, "out": str(out_file), "seed": seed, "episodes": result.episodes,
               "seconds": round(result.seconds, 1), "best": result.best, "episodes_to_96": result.episodes_to_goal,
               "test": result.test, "log": str(out_file.with_suffix(".csv")), "plots": [str(p) for p in plots]}
    _emit(as_json, payload)
    if not as_json:
        b = result.best
        tested = f", testing {result.test['wall_s']:.1f} s" if result.test else ""
        out.print(f"wrote {out_file} (training {payload['seconds']} s{tested}); best held-out success {b.get('success_rate', 0):.1%} "
                  f"at episode {b.get('episode')}, episodes to 96%: {result.episodes_to_goal or 'not reached'}; "
                  + (f"on {result.test['scenes']} fresh test scenes {describe_test(result.test)}; " if result.test else "")
                  + f"log {payload['log']}; plots {', '.join(payload['plots']) or 'none'}")


@app.command("camera")
def camera_cmd(keyboard: KeyboardOpt = None, keyboard_file: KeyboardFileOpt = None, seed: SeedOpt = 0,
               yaw_range: YawOpt = 5.0, as_json: JsonOpt = False, gui: GuiOpt = False, record: RecordOpt = None,
               view: ViewOpt = "overview", robot: RobotOpt = "sim", ros_master: RosMasterOpt = None,
               key_device: KeyDevOpt = None, key_topic: KeyTopicOpt = None, speed_scale: SpeedOpt = 1.0,
               dry_run_mm: DryRunOpt = None, randomize: RandomizeOpt = False) -> None:
    """Measure the head camera's mounting with the hands' markers and keep it in this setup's calibration file
    (calibrate and type reuse it while it is valid)."""
    from .camera_calibration import CameraCalibrationError, apply, self_calibrate, setup_path, store_problem
    kb = _keyboard(keyboard, keyboard_file)
    _check_yaw(yaw_range)
    _check_buildable(kb, robot)
    if (problem := store_problem()) is not None:    # keeping it is this command's job: say so before moving
        raise InputError(f"the camera's calibration could not be kept: {problem} (TYPIST_HOME sets where)")
    with robot_session(robot, kb, seed, yaw_range, gui,
                  RobotLink(ros_master, key_device, key_topic, speed_scale, dry_run_mm), record, view,
                  randomize=randomize) as (driver, truth):
        try:
            cal = self_calibrate(robot_view(driver))
        except CameraCalibrationError as e:
            _emit(as_json, {"setup": driver.setup_id, "file": None, "seed": seed, "stopped": str(e)})
            raise JobFailed(f"camera calibration failed: {e}") from None
        path = setup_path(driver.setup_id)
        cal.save(path)
        apply(driver, cal)
        camera = _camera_payload(cal, driver, truth)
    payload = {"setup": driver.setup_id, "file": str(path), **camera, "seed": seed}
    _emit(as_json, payload)
    if not as_json:
        t = Table(title=f"camera self-calibration, setup {driver.setup_id}")
        for col in ("measured", "value"):
            t.add_column(col)
        t.add_row("offset from the drawing", f"{camera['offset_mm']:.2f} mm, {camera['rotation_deg']:.3f} deg")
        t.add_row("reprojection (RMS / max)", f"{camera['rms_px']:.2f} / {camera['max_px']:.2f} px")
        t.add_row("sightings used / found / poses", f"{camera['points']} / {camera['sightings']} / {camera['poses']}")
        t.add_row("time", f"{camera['sim_seconds']:.1f} s")
        if camera["error_mm"] is not None:
            t.add_row("error against the simulator's truth", f"{camera['error_mm']:.2f} mm, {camera['error_deg']:.3f} deg")
        out.print(t)
        out.print(f"kept in {path}")


@app.command("keyboards")
def keyboards_cmd(keyboard: KeyboardOpt = None, keyboard_file: KeyboardFileOpt = None, as_json: JsonOpt = False,
                  seed: SeedOpt = 0) -> None:
    """List the built-in keyboards; with --keyboard or --keyboard-file, what typist reads in that one."""
    if keyboard or keyboard_file:
        _inspect_keyboard(keyboard, keyboard_file, as_json, seed)
        return
    rows = []
    for name in BUILTIN_NAMES:
        kb = builtin_keyboard(name)
        rows.append({"name": name, "title": kb.name, "keys": len(kb.keys), "case_mm": list(kb.case_size),
                     "pitch_mm": list(kb.pitch), "travel_mm": kb.travel_mm})
    _emit(as_json, {"keyboards": rows, "seed": seed})
    if not as_json:
        from rich import box
        t = Table(title="built-in keyboards (paper, Table 3)", box=box.SIMPLE_HEAD, padding=0, pad_edge=False)
        for col in ("name", "keys", "case (mm)", "pitch (mm)", "travel (mm)", "kind"):
            t.add_column(col)
        for r in rows:
            # the title's kind alone: its name and case size are columns of their own
            kind = re.sub(r"^Keyboard \S+ \((.*?)(, [\d.]+ x [\d.]+ mm)?\)$", r"\1", r["title"])
            t.add_row(r["name"], str(r["keys"]), "x".join(f"{v:g}" for v in r["case_mm"]),
                      f"{r['pitch_mm'][0]:g}", f"{r['travel_mm']:g}", kind)
        out.print(t)




def _inspect_keyboard(name: str | None, path: Path | None, as_json: bool, seed: int) -> None:
    """One layout as typist reads it, before any robot moves: its geometry, the named keys it found,
    the characters it cannot type and why, and whether `calibrate` and `type` take it (exit 0) or not
    (exit 1, each reason a line). A file typist cannot read at all is bad input (exit 2)."""
    from .drivers.sim import check_buildable
    from .keyboard import TEXT_CHARS
    from .typewriter import TypingError, plan_strokes, require_backspace
    kb = _load_keyboard(name, path)
    problems = []
    for check in (lambda: _usable(kb), lambda: check_buildable(kb, 0.0), lambda: require_backspace(kb)):
        try:
            check()
        except (KeyboardError, TypingError, ValueError) as e:
            problems.append(str(e))
    cannot = {ch: "no key types it" for ch in kb.unsupported_chars(TEXT_CHARS)}     # character -> why
    for ch in TEXT_CHARS:
        if ch in cannot or not kb.named("backspace"):
            continue
        try:
            plan_strokes(kb, ch)
        except TypingError as e:        # a key, but no way to press it (a Shift on the wrong side)
            cannot[ch] = str(e).replace(repr(ch), "it")
    named = {n: len(kb.named(n)) for n in NAMED_KEYS}
    try:
        far = [kb.keys[i].name for i in sorted(beyond_reach(kb))]
    except KeyboardError:           # (no 'A' or 'L' to measure from: a problem above)
        far = []
    from .drivers.key_codes import check_codes_readable
    try:                # the real robot reads a keyboard's key codes, which name places, not keycaps
        check_codes_readable(kb)
        key_device = None
    except KeyboardError as e:
        key_device = str(e)
    payload = {"keyboard": kb.name, "source": str(path) if path else name, "keys": len(kb.keys),
               "case_mm": [round(v, 2) for v in kb.case_size], "pitch_mm": list(kb.pitch),
               "travel_mm": kb.travel_mm, "named_keys": named, "usable": not problems, "problems": problems,
               "cannot_type": "".join(cannot), "key_device_problem": key_device, "beyond_reach": far, "seed": seed}
    _emit(as_json, payload)
    if not as_json:
        out.print(f"{kb.name}: {len(kb.keys)} keys, case {kb.case_size[0]:.1f} x {kb.case_size[1]:.1f} mm, "
                  f"pitch {kb.pitch[0]:g} mm, travel {kb.travel_mm:g} mm", markup=False, highlight=False)
        out.print("named keys: " + ", ".join(f"{n} {c}" for n, c in named.items()), markup=False, highlight=False)
        shown = {"\n": "newline", "\t": "tab", " ": "space"}
        if cannot:
            reasons = {}
            for ch, why in cannot.items():
                reasons.setdefault(why, []).append(shown.get(ch, ch))
            for why, chars in reasons.items():
                out.print(f"cannot type {' '.join(chars)}: {why}", markup=False, highlight=False, soft_wrap=True)
        else:
            out.print("types every printable ASCII character, newline and tab", markup=False, highlight=False)
        if far and not problems:
            out.print(f"left out, beyond the arms' reach: {len(far)} keys ({', '.join(far[:6])}"
                      f"{', ...' if len(far) > 6 else ''})", markup=False, highlight=False, soft_wrap=True)
        for problem in problems:
            out.print(f"[red]not usable[/]: {problem}", soft_wrap=True)
        if not problems:
            out.print("[green]usable[/]: typist calibrate and typist type take it")
        if key_device and not problems:
            out.print(f"but not on the real robot with --key-device: {key_device}", markup=False,
                      highlight=False, soft_wrap=True)
    if problems:
        raise JobFailed("")


def main(argv: list[str] | None = None) -> int:
    """Entry point: known errors become one line and an exit code; a traceback only with TYPIST_DEBUG=1."""
    from .drivers.base import DriverError
    from .keyframe import KeyFrameError
    from .kinematics import IKError
    from .model_files import ModelFileError
    from .policies import PolicyError
    from .typewriter import TypingError
    args = sys.argv[1:] if argv is None else argv
    as_json = "--json" in args
    def fail(code: int, message: str) -> int:
        if message:
            err.print(f"error: {message}", markup=False, highlight=False, soft_wrap=True)
            if as_json and code == 2:
                _emit(True, {"error": message})
        return code
    try:
        if as_json:
            with _StdoutForJsonOnly():
                app(args=args, prog_name="typist", standalone_mode=False)
        else:
            app(args=args, prog_name="typist", standalone_mode=False)
        return 0
    except typer.Exit as e:
        return e.exit_code
    except ExitWith as e:
        return e.code
    except NoArgsIsHelpError as e:            # the help, as it is: not an error to flatten into a line
        err.print(e.format_message(), markup=False, highlight=False, soft_wrap=True)
        return 2
    except UsageError as e:
        return fail(2, e.format_message().replace("\n", " ") + _dash_text_hint(e))
    except ClickException as e:
        return fail(2, e.format_message().replace("\n", " "))
    except KeyboardInterrupt:           # Ctrl-C before a job began (nothing had moved)
        return fail(130, "interrupted")
    except typer.Abort:
        return fail(1, "interrupted")
    except (InputError, KeyboardError, TypingError, PolicyError, KeyFrameError, ModelFileError) as e:
        return fail(2, str(e))
    except (JobFailed, IKError, DriverError) as e:
        if os.environ.get("TYPIST_DEBUG"):
            raise
        return fail(1, str(e))


if __name__ == "__main__":
    sys.exit(main())
