"""A job's hold on the robot: the driver opened and set up (speed, the dry run's floor), the video
attached, SIGINT and SIGTERM turned into a stop between control ticks, and the way back home after one.
The CLI's commands run their jobs inside `robot_session` and `signals_stop_the_job`."""
from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError
from .keyboard import Keyboard, KeyboardError


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived: the job stops, lifts the arms, goes home and reports (exit 128 + N)."""

    def __init__(self, signum: int):
        import signal
        super().__init__(signal.Signals(signum).name)
        self.signum, self.name = signum, signal.Signals(signum).name


@contextmanager
def signals_stop_the_job(driver):
    """SIGINT and SIGTERM become `Interrupted` while a job runs, raised at the end of the driver's next
    control tick (never inside one: a half-streamed tick would leave the arm's commands inconsistent).
    A second signal interrupts the homing that follows the first."""
    import signal
    pending: list[int] = []

    def handler(signum, frame):
        pending.append(signum)

    def at_tick_end(_driver):
        if pending:
            raise Interrupted(pending.pop())
    saved = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            saved[sig] = signal.signal(sig, handler)
    except ValueError:          # not the main thread (a test calling main()): leave signals alone
        pass
    driver.add_tick_hook(at_tick_end)
    try:
        yield
    finally:
        driver.remove_tick_hook(at_tick_end)
        for sig, old in saved.items():
            signal.signal(sig, old)


def lift_and_go_home(driver) -> str:
    """After an interruption: fingers up, hands raised clear of the keys, then the home pose.
    Returns "home", or "stopped" where the arms could not get there (the reason is in the report)."""
    import numpy as np

    from .drivers.base import DriverError
    from .kinematics import IKError
    from .motion import go_home, move_tips_and_wait, wait_retracted
    from .robot_model import ARMS
    try:
        for arm in ARMS:
            driver.release(arm)
        for arm in ARMS:
            wait_retracted(driver, arm)
        try:
            tips = driver.tip_positions()
            move_tips_and_wait(driver, {a: tips[a] + np.array([0.0, 0.0, 0.04]) for a in ARMS}, lock_torso=True)
        except (IKError, DriverError):
            pass                # already high, or out of reach: go home from here
        go_home(driver)
        return "home"
    except (IKError, DriverError, KeyboardInterrupt):
        return "stopped"


def run_figures(driver, injected) -> dict:
    """What every type / calibrate report adds: the faults injected, what the robot noticed and did,
    and its safety figures over every control tick."""
    return {"faults": injected.report() if injected is not None else [], "recovered": list(driver.incidents),
            "safety": driver.safety.summary()}


@dataclass(frozen=True)
class RobotLink:
    """How to reach the robot (`--robot thormang3`) and how carefully to move it (any robot)."""
    ros_master: str | None = None
    key_device: str | None = None
    key_topic: str | None = None
    speed_scale: float = 1.0
    dry_run_mm: float | None = None

    def check(self, robot: str) -> None:
        if robot not in ("sim", "thormang3"):
            raise InputError(f"--robot must be sim or thormang3, not '{robot}'")
        if not 0 < self.speed_scale <= 1:
            raise InputError(f"--speed-scale must be in (0, 1], not {self.speed_scale:g}")
        if self.dry_run_mm is not None and not 0 <= self.dry_run_mm <= 100:
            raise InputError(f"--dry-run-mm must be between 0 and 100, not {self.dry_run_mm:g}")
        if robot == "thormang3" and not (self.key_device or self.key_topic):
            raise InputError("--robot thormang3 needs --key-device (the keyboard's /dev/input/eventN) or --key-topic")


def open_driver(robot: str, kb: Keyboard, seed: int, yaw: float, gui: bool, link: RobotLink, randomize: bool = False,
                 faults=(), count: str = "characters", tilt: float = 0.0):
    """(driver, ground truth or None). The real robot has no ground truth: its errors are null."""
    link.check(robot)
    if robot == "sim":
        from .drivers.sim import open_sim
        driver, truth = open_sim(kb, seed, yaw, gui, randomize, faults, count, tilt_deg=tilt)
    else:
        driver, truth = open_thormang3(kb, link), None
    driver.speed_scale = link.speed_scale
    if link.dry_run_mm is not None:
        from .dry_run import floor_z
        driver.floor_z = floor_z(driver, kb, link.dry_run_mm)
    return driver, truth


def open_thormang3(kb: Keyboard, link: RobotLink):
    """The real robot's driver (the framework's start-up runs as it connects). A robot that cannot be
    reached is a configuration error, reported before anything moves."""
    from .drivers.base import DriverError
    from .drivers.ros.messages import RosUnavailable
    from .drivers.thormang3 import EvdevKeyInput, Thormang3Driver
    from .drivers.key_codes import check_codes_readable
    keys = None
    if not link.key_topic:      # the keyboard first: a wrong device is said before the robot is reached
        try:
            check_codes_readable(kb)            # its key codes must name the layout's keys
            keys = EvdevKeyInput(link.key_device, clock=time.monotonic)
        except (DriverError, KeyboardError) as e:
            raise InputError(str(e)) from None
    try:
        from .drivers.ros.bus import RospyBus, TopicKeyInput
        bus = RospyBus(link.ros_master)
        keys = keys or TopicKeyInput(bus, link.key_topic, clock=time.monotonic)
        driver = Thormang3Driver(bus, kb, keys)
        keys.clock = driver.time            # keystroke times on the driver's clock
        return driver
    except (DriverError, RosUnavailable, OSError, ValueError) as e:
        raise InputError(f"cannot reach the robot: {e}") from None


def video_recorder(record: Path | None, view: str):
    from .recording import VIEWS, VideoRecorder
    if view not in VIEWS:       # (bad input even with nothing to record)
        raise InputError(f"--view must be one of {', '.join(VIEWS)}, not {view!r}")
    if record is None:
        return None
    try:
        return VideoRecorder(record, render=None)
    except ValueError as e:
        raise InputError(str(e)) from None


def attach_video(recorder, driver, view: str, caption=None) -> None:
    if recorder is None:
        return
    recorder.caption = caption
    if view == "overview" and not hasattr(driver, "render_overview"):
        raise InputError("--view overview exists only in the simulator; use --view head")
    recorder.render = driver.render_overview if view == "overview" else (
        lambda: driver.camera_frame()[::2, ::2].copy())
    driver.add_tick_hook(recorder.tick)


@contextmanager
def robot_session(robot, kb, seed, yaw_range, gui, link, record, view, caption=None, randomize=False, faults=(),
             count="characters", tilt=0.0):
    """An opened driver (and ground truth, None on the real robot) with the video recorder attached;
    both are closed however the job ends."""
    rec = video_recorder(record, view)
    driver, truth = open_driver(robot, kb, seed, yaw_range, gui, link, randomize, faults, count, tilt)
    try:
        attach_video(rec, driver, view, caption)
        yield driver, truth
    finally:
        try:
            if rec:
                rec.hold_end()
        except Exception:       # noqa: BLE001 - best effort: a robot that failed may not render; its error stands
            pass
        finally:
            driver.close()
            if rec:
                rec.close()


def dry_run_watch(driver, kb, dry_run_mm):
    """With --dry-run-mm, what the rehearsal did (how low the fingertips went, any key that registered)."""
    if dry_run_mm is None:
        return None
    from .dry_run import DryRunWatch
    return DryRunWatch(driver, kb, dry_run_mm)


def link_stats(driver) -> dict:
    """The real robot's link figures (joint-state rate, camera rate, latency, lag), for its JSON."""
    stats = getattr(driver, "stats", None)
    return {"link": stats.summary()} if stats is not None else {}
