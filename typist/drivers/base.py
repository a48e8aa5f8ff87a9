"""The driver interface: what calibration, typing, the RL environment and the benchmark may use.

Per arm ('left', 'right') a driver takes joint targets (from the IK) and press commands; it gives
back camera frames, joint encoders, fingertip positions by forward kinematics, keystroke events and
the press actuator's extension. Simulator ground truth is NOT here: see `drivers.sim.SimGroundTruth`.

Safety lives in this base class, once for both drivers: joint limits, a workspace box for the
fingertips, joint speed and acceleration (every motion is a speed-limited trajectory) and the finger
force cap. Subclasses only implement the `_hw_*` hooks.
"""
from __future__ import annotations

import abc
from dataclasses import dataclass

import cv2
import numpy as np

from ..kinematics import DualArmIK
from ..robot_model import ARMS, RobotModel


class DriverError(RuntimeError):
    """The robot refused or could not carry out a command."""


class SafetyError(DriverError):
    """A command outside the safety limits (workspace, joint limits); nothing was moved."""


@dataclass(frozen=True)
class KeyEvent:
    key_index: int      # the key's index in the keyboard file
    name: str           # its canonical name ('a', 'shift', ...)
    down: bool          # True at actuation, False at release
    time: float         # s, driver clock


def fit_frame(frame: np.ndarray, size: tuple[int, int] | None) -> np.ndarray:
    """A full camera frame brought to `size` (W, H) the way `Driver.camera_frame` promises: scaled to
    the width, then centre-cropped (or padded) to the height."""
    if size is None or (frame.shape[1], frame.shape[0]) == tuple(size):
        return frame
    width, height = size
    scaled_h = round(frame.shape[0] * width / frame.shape[1])
    scaled = cv2.resize(frame, (width, scaled_h), interpolation=cv2.INTER_AREA)
    top = (scaled_h - height) // 2
    if top >= 0:
        return scaled[top:top + height].copy()
    return cv2.copyMakeBorder(scaled, -top, height - scaled_h + top, 0, 0, cv2.BORDER_CONSTANT)


class JointPath:
    """A time-parameterised path through joint-space waypoints: a trapezoidal speed profile along the
    path, scaled so that no joint exceeds the speed or acceleration limit (each segment's length is
    its largest joint change, so a unit path speed is a unit speed of the fastest joint)."""

    def __init__(self, waypoints: list[dict[str, float]], vmax: float, amax: float, t0: float):
        self.names = list(waypoints[-1])
        self.q = np.array([[w[n] for n in self.names] for w in waypoints], float)
        seg = np.max(np.abs(np.diff(self.q, axis=0)), axis=1) if len(self.q) > 1 else np.zeros(0)
        self.s = np.concatenate([[0.0], np.cumsum(seg)])
        self.t0 = t0
        dist = float(self.s[-1])
        t_acc = vmax / amax
        if dist < vmax * t_acc:       # triangle profile: never reaches full speed
            t_acc = float(np.sqrt(dist / amax))
            self.vpeak = amax * t_acc
            self.duration = 2 * t_acc
        else:
            self.vpeak = vmax
            self.duration = 2 * t_acc + (dist - vmax * t_acc) / vmax
        self.t_acc, self.amax, self.dist = t_acc, amax, dist

    def _s(self, t: float) -> float:
        t = min(max(t, 0.0), self.duration)
        a, ta = self.amax, self.t_acc
        if t < ta:
            return 0.5 * a * t * t
        if t < self.duration - ta:
            return 0.5 * a * ta * ta + self.vpeak * (t - ta)
        rest = self.duration - t
        return self.dist - 0.5 * a * rest * rest

    def sample(self, t: float) -> dict[str, float]:
        if self.dist <= 0:
            return dict(zip(self.names, self.q[-1].tolist()))
        s = min(self._s(t - self.t0), self.dist)
        i = int(np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.s) - 2))
        f = (s - self.s[i]) / max(self.s[i + 1] - self.s[i], 1e-12)
        return dict(zip(self.names, (self.q[i] + f * (self.q[i + 1] - self.q[i])).tolist()))

    def done(self, t: float) -> bool:
        return t - self.t0 >= self.duration


class Driver(abc.ABC):
    """One THORMANG3, simulated or real. Use as a context manager so a crash still disconnects."""

    def __init__(self, model: RobotModel):
        self.model = model
        self.ik = DualArmIK(model)
        self._trajectories: list[JointPath] = []   # running motions, on disjoint joint sets
        self._tick_hooks = []
        self._limits = {}
        for name in model.arm_joints:
            lo, hi = self.ik.robot.get_joint_limits(name)
            self._limits[name] = (float(lo), float(hi))
        # What the robot believes about its setup until it measures it (camera_calibration): the camera
        # mounted as designed, the table where it was set up.
        self.camera_correction = np.eye(4)      # the camera's optical frame in the nominal one
        self.table_z = model.table_z            # table top, base frame (m)
        self.setup_id = "robot"                 # names this robot setup's calibration file
        # For first runs on hardware: every motion slower by this factor (speeds and accelerations), and
        # a floor the fingertips never go below (a dry run: set it above the key tops, nothing is pressed).
        self.speed_scale = 1.0
        self.floor_z: float | None = None
        self.key_log: list[KeyEvent] = []     # every keystroke event delivered: what the computer got

    # Whether a finger stopped by a surface shows it (the press stalls): then the table can be found by
    # touch. The simulated finger's force-limited actuator does; the stock THORMANG3 arm has no sensing
    # for it, so the real driver keeps the table height it was set up with.
    senses_contact: bool = False

    # -- lifecycle ---------------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @abc.abstractmethod
    def close(self) -> None: ...

    # -- sensing (hooks) ---------------------------------------------------------------------
    @abc.abstractmethod
    def time(self) -> float:
        """Seconds on the driver's clock: simulated time, or wall time on the real robot."""

    @abc.abstractmethod
    def joint_positions(self) -> dict[str, float]:
        """Encoder readings of every joint (arms, torso, head, press actuators)."""

    @abc.abstractmethod
    def camera_frame(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """The head camera's current image, HxWx3 uint8 RGB; with `size` (W, H), brought to that size
        keeping the full horizontal field of view (rows are cropped evenly top and bottom, or added)."""

    def camera_region(self, region: tuple[int, int, int, int], size: tuple[int, int]) -> np.ndarray:
        """The part (u0, v0, u1, v1), in pixels of a full camera frame, of the head camera's current image,
        area-resized to `size` (W, H). Parts outside the frame are black."""
        frame = self.camera_frame()
        u0, v0, u1, v1 = map(int, region)
        h, w = frame.shape[:2]
        pad = max(0, -u0, -v0, u1 - w, v1 - h)
        if pad:
            frame = cv2.copyMakeBorder(frame, pad, pad, pad, pad, cv2.BORDER_CONSTANT)
        crop = frame[v0 + pad:v1 + pad, u0 + pad:u1 + pad]
        return cv2.resize(crop, tuple(size), interpolation=cv2.INTER_AREA)

    def keystrokes(self) -> list[KeyEvent]:
        """Keystroke events since the last call (the keyboard's own report), oldest first; each is
        kept in `key_log` too, so a run stopped by a fault mid-press still knows what it typed."""
        events = self._hw_keystrokes()
        self.key_log.extend(events)
        return events

    def final_keystrokes(self) -> list[KeyEvent]:
        """After a stop: the events still on their way (a real keyboard's report lags a little)."""
        return self.keystrokes()

    @abc.abstractmethod
    def _hw_keystrokes(self) -> list[KeyEvent]:
        """Keystroke events since the last call, from the keyboard."""

    @abc.abstractmethod
    def press_extension(self, arm: str) -> float:
        """How far the press actuator is extended (m), from its encoder."""

    # -- acting (hooks) ----------------------------------------------------------------------
    @abc.abstractmethod
    def _hw_set_joints(self, q: dict[str, float]) -> None:
        """Stream one set of joint position targets (already checked and speed-limited)."""

    @abc.abstractmethod
    def _hw_press(self, arm: str, extension: float, force: float) -> None:
        """Drive the press actuator towards `extension` (m) with at most `force` (N)."""

    @abc.abstractmethod
    def _hw_advance(self, dt: float) -> None:
        """Let `dt` seconds pass (step the simulator, or sleep on the real robot)."""

    control_dt: float = 1 / 240

    # -- derived sensing ---------------------------------------------------------------------
    def tip_positions(self, pressing: bool = False) -> dict[str, np.ndarray]:
        """Fingertip positions in the base frame by forward kinematics from the encoders; with
        `pressing`, the tip of the extended press actuator rather than its rest point."""
        q = self.joint_positions()
        tips = self.ik.tip_positions({n: q[n] for n in self.model.arm_joints})
        if pressing:
            down = np.array([0.0, 0.0, -1.0])   # the finger points down whenever it presses
            tips = {arm: tips[arm] + down * self.press_extension(arm) for arm in ARMS}
        return tips

    def camera_pose(self) -> np.ndarray:
        """4x4 pose of the camera's optical frame in the base frame: FK of the head joints, and the
        mounting as the camera's self-calibration measured it (`camera_correction`)."""
        return self.nominal_camera_pose() @ self.camera_correction

    def nominal_camera_pose(self) -> np.ndarray:
        """The camera pose by FK alone, as if it were mounted exactly as designed."""
        q = self.joint_positions()
        self.ik._set_state(q)
        return np.array(self.ik.robot.get_T_world_frame(self.model.camera.frame))

    def marker_positions(self) -> dict[str, np.ndarray]:
        """Base-frame centres of the hands' calibration markers, by FK of the encoders."""
        q = self.joint_positions()
        return {arm: self.ik.frame_position(q, self.model.markers[arm].frame) for arm in ARMS}

    # -- safe commands -----------------------------------------------------------------------
    def check_tip(self, arm: str, tip: np.ndarray) -> None:
        """Refuse a fingertip position outside the workspace box, or below the dry-run floor."""
        if np.any(tip < self.model.workspace_min) or np.any(tip > self.model.workspace_max):
            raise SafetyError(f"the {arm} fingertip target {np.round(tip, 3).tolist()} m is outside the workspace box")
        if self.floor_z is not None and tip[2] < self.floor_z - 1e-6:
            raise SafetyError(f"the {arm} fingertip target is {(self.floor_z - tip[2]) * 1000:.0f} mm below the "
                              "dry-run floor")

    def check_joint_target(self, q: dict[str, float], current: dict[str, float] | None = None) -> None:
        """Refuse joint targets outside the joint limits or putting a fingertip outside the workspace;
        joints not in `q` stay where they are (`current`, read from the encoders if not given)."""
        for name, value in q.items():
            lo, hi = self._limits[name]
            if not lo - 1e-6 <= value <= hi + 1e-6:
                raise SafetyError(f"joint {name} target {value:.3f} rad is outside [{lo:.3f}, {hi:.3f}]")
        current = self.joint_positions() if current is None else current
        tips = self.ik.tip_positions({**{n: current[n] for n in self.model.arm_joints}, **q})
        for arm, tip in tips.items():
            self.check_tip(arm, tip)

    def move_joints(self, q: dict[str, float]) -> float:
        """Start a speed-limited motion straight to `q` in joint space; returns its duration (s)."""
        return self.move_path([q])

    def move_path(self, waypoints: list[dict[str, float]]) -> float:
        """Start a speed-limited motion through joint-space waypoints (all over the same joints, a
        subset of the IK joints) from the current pose; returns its duration (s). It replaces any
        running motion of those joints; motions of other joints go on (one arm can move while the
        other presses)."""
        current = self.joint_positions()
        for q in waypoints:
            self.check_joint_target(q, current)
        names = set(waypoints[-1])
        start = {n: current[n] for n in names}
        traj = JointPath([start] + list(waypoints), self.model.velocity_limit * self.speed_scale,
                         self.model.acceleration_limit * self.speed_scale, self.time())
        self._trajectories = [t for t in self._trajectories if not set(t.names) & names] + [traj]
        return traj.duration

    def add_tick_hook(self, fn) -> None:
        """Call fn(driver) after every control tick (video recording)."""
        self._tick_hooks.append(fn)

    def moving(self, joints: set[str] | None = None) -> bool:
        """Whether a motion (of any of `joints`, or of any joint) is still running."""
        return any(joints is None or set(t.names) & joints for t in self._trajectories)

    def press(self, arm: str, force_fraction: float = 1.0) -> None:
        """Extend the arm's press actuator with a force up to the cap (`force_fraction` of it), never
        below the dry-run floor."""
        force = float(np.clip(force_fraction, 0.0, 1.0)) * self.model.press_force
        stroke = self.model.press_stroke
        if self.floor_z is not None:
            stroke = float(np.clip(self.tip_positions()[arm][2] - self.floor_z, 0.0, stroke))
        self._hw_press(arm, stroke, force)

    def hold_press(self, arm: str) -> None:
        """The pressed key is to be held (Shift): no deeper than it needs. The simulated finger's
        force-limited actuator rests on the key by itself."""

    def release(self, arm: str) -> None:
        self._hw_press(arm, 0.0, self.model.press_force)

    def advance(self, dt: float) -> None:
        """Let time pass in control ticks, streaming the current trajectory."""
        end = self.time() + dt - 1e-9
        while self.time() < end:
            t_next = self.time() + self.control_dt
            if self._trajectories:
                q = {}
                for traj in self._trajectories:
                    q.update(traj.sample(t_next))
                self._hw_set_joints(q)
                self._trajectories = [t for t in self._trajectories if not t.done(t_next)]
            self._hw_advance(self.control_dt)
            for hook in self._tick_hooks:
                hook(self)

    def wait_motion(self, joints: set[str] | None = None, timeout: float = 10.0) -> None:
        start = self.time()
        while self.moving(joints):
            if self.time() - start > timeout:
                raise DriverError("motion did not finish in time")
            self.advance(self.control_dt)
