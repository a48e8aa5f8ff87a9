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
import bisect
import logging
from dataclasses import dataclass

import cv2
import numpy as np

from ..kinematics import DualArmIK
from ..robot_model import ARMS, RobotModel


FRAME_TRIES = 20            # a camera image that is missing, black or frozen is tried again this often ...
FRAME_RETRY_S = 0.1        # ... this far apart (2 s in all)
STALE_IMAGE_S = 0.3        # an image whose time stamp has not moved and is this old is a frozen camera's
BLACK_LEVEL = 12           # an image with under 1% of its values at this or above is black
                           # (counted, not a percentile: this check runs on every frame)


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


def rest_to_rest(dq: float, vmax: float, amax: float) -> float:
    """The shortest time to move a joint by `dq` from rest to rest within `vmax` and `amax`."""
    dq = abs(dq)
    if dq <= vmax * vmax / amax:
        return 2.0 * np.sqrt(dq / amax)
    return vmax / amax + dq / vmax


GRID_POINTS = 20            # toppra's grid along a path: its waypoints and this many evenly spaced points
RATE_MARGIN = 1.002         # a path found past a limit at a tick is slowed this much more than it needs (rounding)


class JointPath:
    """A time-parameterised path through joint-space waypoints, within every joint's speed and
    acceleration limits at every control tick.

    The waypoints (IK solutions a few mm apart along a fingertip line) are joined by a C1 cubic
    (Catmull-Rom tangents over the path parameter s, each segment as long as its largest joint change),
    so no joint's velocity jumps where two segments meet: straight segments did, at every waypoint
    (25.7 rad/s^2 against 20 on 1.5% of ticks). Along that curve the speed comes from toppra (Pham &
    Pham 2018: the time-optimal parametrisation of a path under per-joint speed and acceleration
    limits, at its grid points; constant acceleration along s between them): on the 54 paths typing
    sends on keyboard A seed 0, randomised, 1.053x bang-bang on each path's largest joint change, where
    the trapezoid along s it replaced takes 1.212x (benchmarks/motion_timing.py). Sampled every `dt` as the driver streams it, the whole path is then
    slowed (time scaled by k: speeds fall as 1/k, accelerations as 1/k^2) until no joint exceeds
    either limit between the grid points too. Where toppra finds no parametrisation, a trapezoid
    along s (the joints' limits with |dq/ds| <= 1) times the path."""

    def __init__(self, waypoints: list[dict[str, float]], vmax: float, amax: float, t0: float,
                 dt: float | None = None):
        self.names = list(waypoints[-1])
        q = np.array([[w[n] for n in self.names] for w in waypoints], float)
        seg = np.max(np.abs(np.diff(q, axis=0)), axis=1) if len(q) > 1 else np.zeros(0)
        self.q = q[np.concatenate([[True], seg > 1e-12])]      # repeated waypoints add nothing
        self.s = np.concatenate([[0.0], np.cumsum(seg[seg > 1e-12])])
        self.dist = float(self.s[-1])
        self.t0 = t0
        self.tangent = self._tangents()
        self._profile(vmax, amax)
        for _ in range(4 if dt is not None and self.dist > 0 else 0):
            speed, accel = self.peak_rates(dt)
            k = max(speed / vmax, float(np.sqrt(accel / amax)))
            if k <= 1.0:
                break
            k *= RATE_MARGIN
            self._grid_t, self._sd, self._sdd = self._grid_t * k, self._sd / k, self._sdd / k ** 2
            self.duration = float(self._grid_t[-1])
        # The profile and knots as plain floats, for sample's one time a tick (_s_one, _at_one).
        self._one = (self._grid_t.tolist(), self._grid.tolist(), self._sd.tolist(), self._sdd.tolist(),
                     self.s.tolist())

    def _tangents(self) -> np.ndarray:
        q, s = self.q, self.s
        m = np.zeros_like(q)
        if len(q) > 2:
            m[1:-1] = (q[2:] - q[:-2]) / (s[2:] - s[:-2])[:, None]
        if len(q) > 1:
            m[0] = (q[1] - q[0]) / (s[1] - s[0])
            m[-1] = (q[-1] - q[-2]) / (s[-1] - s[-2])
        return m

    def _profile(self, vmax: float, amax: float) -> None:
        """The speed along s at grid points (`_sd`), constant acceleration (`_sdd`) between them, and
        when the path passes each (`_grid_t`)."""
        sd = None
        if self.dist > 0:
            grid = np.unique(np.concatenate([self.s, np.linspace(0.0, self.dist, GRID_POINTS)]))
            sd = _toppra_speeds(self, grid, vmax, amax)
        if sd is None:              # (no motion, or none found)
            grid, sd = self._trapezoid(vmax, amax)
        ds = np.diff(grid)
        self._grid, self._sd = grid, sd
        self._sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2 * np.maximum(ds, 1e-15))
        self._grid_t = np.concatenate([[0.0], np.cumsum(2 * ds / np.maximum(sd[1:] + sd[:-1], 1e-12))])
        self.duration = float(self._grid_t[-1])

    def _trapezoid(self, vmax: float, amax: float) -> tuple[np.ndarray, np.ndarray]:
        """Grid and speeds of a trapezoidal (or triangular) speed profile along s."""
        dist = self.dist
        if dist <= 0:
            return np.array([0.0, 0.0]), np.zeros(2)
        ramp = min(0.5 * vmax * vmax / amax, dist / 2)
        grid = np.unique([0.0, ramp, dist - ramp, dist])
        return grid, np.sqrt(np.maximum(0.0, 2 * amax * np.minimum(grid, dist - grid)))

    def _s(self, t):
        """Path parameter at time(s) t since the start (vectorised)."""
        t = np.clip(np.asarray(t, float), 0.0, self.duration)
        i = np.clip(np.searchsorted(self._grid_t, t, side="right") - 1, 0, len(self._grid) - 2)
        tau = t - self._grid_t[i]
        return np.minimum(self._grid[i] + self._sd[i] * tau + 0.5 * self._sdd[i] * tau * tau, self.dist)

    def _at(self, s) -> np.ndarray:
        s = np.minimum(np.atleast_1d(s), self.dist)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.s) - 2)
        h = self.s[i + 1] - self.s[i]
        u = ((s - self.s[i]) / h)[:, None]
        hh = h[:, None]
        return ((2 * u ** 3 - 3 * u ** 2 + 1) * self.q[i] + (u ** 3 - 2 * u ** 2 + u) * hh * self.tangent[i]
                + (-2 * u ** 3 + 3 * u ** 2) * self.q[i + 1] + (u ** 3 - u ** 2) * hh * self.tangent[i + 1])

    def time_at(self, s) -> np.ndarray:
        """When (s since the start) the path parameter reaches `s`: the inverse of the speed profile."""
        s = np.clip(np.atleast_1d(np.asarray(s, float)), 0.0, self.dist)
        i = np.clip(np.searchsorted(self._grid, s, side="right") - 1, 0, len(self._grid) - 2)
        d, sd, sdd = s - self._grid[i], self._sd[i], self._sdd[i]
        root = np.sqrt(np.maximum(sd * sd + 2 * sdd * d, 0.0))
        tau = np.where(np.abs(sdd) > 1e-12, (root - sd) / np.where(np.abs(sdd) > 1e-12, sdd, 1.0),
                       d / np.maximum(sd, 1e-12))
        return self._grid_t[i] + tau

    def waypoint_times(self, waypoints: list[dict[str, float]]) -> np.ndarray:
        """When (s since the start) the path passes each of `waypoints`, the ones it was built from
        after its start (repeated ones included)."""
        q = np.array([self.q[0]] + [[w[n] for n in self.names] for w in waypoints], float)
        return self.time_at(np.cumsum(np.max(np.abs(np.diff(q, axis=0)), axis=1)))

    def peak_rates(self, dt: float) -> tuple[float, float]:
        """The largest joint speed and acceleration of the path sampled every `dt`, from rest to rest."""
        t = np.arange(0, int(np.ceil(self.duration / dt)) + 2) * dt
        q = self._at(self._s(t))
        v = np.vstack([np.zeros((1, q.shape[1])), np.diff(q, axis=0) / dt])
        a = np.diff(v, axis=0) / dt
        return float(np.max(np.abs(v))), float(np.max(np.abs(a)))

    def sample(self, t: float) -> dict[str, float]:
        if self.dist <= 0:
            return dict(zip(self.names, self.q[-1].tolist()))
        return dict(zip(self.names, self._at_one(self._s_one(t - self.t0)).tolist()))

    # One time a tick: _s and _at's arithmetic, operation for operation, in plain floats (their numpy
    # calls on one value cost 0.4 ms a tick, more than the physics; tests/test_motion.py checks the
    # two agree to the bit).
    def _s_one(self, t: float) -> float:
        grid_t, grid, sd, sdd, _ = self._one
        t = min(max(float(t), 0.0), self.duration)
        i = min(max(bisect.bisect_right(grid_t, t) - 1, 0), len(grid) - 2)
        tau = t - grid_t[i]
        return min(grid[i] + sd[i] * tau + 0.5 * sdd[i] * tau * tau, self.dist)

    def _at_one(self, s: float) -> np.ndarray:
        knots = self._one[4]
        s = min(s, self.dist)
        i = min(max(bisect.bisect_right(knots, s) - 1, 0), len(knots) - 2)
        h = knots[i + 1] - knots[i]
        u = (s - knots[i]) / h
        uu = np.array([u])              # (numpy's own powers, as _at's: its pow differs from the C
        u2, u3 = float((uu ** 2)[0]), float((uu ** 3)[0])     # library's in the last bit)
        return ((2 * u3 - 3 * u2 + 1) * self.q[i] + (u3 - 2 * u2 + u) * h * self.tangent[i]
                + (-2 * u3 + 3 * u2) * self.q[i + 1] + (u3 - u2) * h * self.tangent[i + 1])

    def done(self, t: float) -> bool:
        return t - self.t0 >= self.duration


_TOPPRA: dict = {}       # toppra, its path class for a JointPath's curve, its constraints per (joints, vmax, amax)


def _toppra():
    """toppra and a toppra path class for a JointPath's own C1 cubic (imported on first use)."""
    if not _TOPPRA:
        import toppra
        import toppra.algorithm
        import toppra.constraint
        from toppra.interpolator import AbstractGeometricPath
        logging.getLogger("toppra").setLevel(logging.ERROR)    # a path it cannot time falls back, quietly

        class Curve(AbstractGeometricPath):
            """The cubic of a JointPath (`path`) and its first and second derivatives along s."""

            def __init__(self, path: JointPath):
                self.path = path

            def __call__(self, ss, order=0):
                p = self.path
                ss = np.atleast_1d(np.asarray(ss, float))
                i = np.clip(np.searchsorted(p.s, ss, side="right") - 1, 0, len(p.s) - 2)
                h = (p.s[i + 1] - p.s[i])[:, None]
                u = (ss[:, None] - p.s[i][:, None]) / h
                if order == 0:
                    b = [2 * u**3 - 3 * u**2 + 1, (u**3 - 2 * u**2 + u) * h, -2 * u**3 + 3 * u**2, (u**3 - u**2) * h]
                elif order == 1:
                    b = [(6 * u**2 - 6 * u) / h, 3 * u**2 - 4 * u + 1, (-6 * u**2 + 6 * u) / h, 3 * u**2 - 2 * u]
                else:
                    b = [(12 * u - 6) / h**2, (6 * u - 4) / h, (-12 * u + 6) / h**2, (6 * u - 2) / h]
                return b[0] * p.q[i] + b[1] * p.tangent[i] + b[2] * p.q[i + 1] + b[3] * p.tangent[i + 1]

            @property
            def dof(self):
                return self.path.q.shape[1]

            @property
            def path_interval(self):
                return np.array([0.0, self.path.dist])

        _TOPPRA.update(toppra=toppra, curve=Curve, limits={})
    return _TOPPRA


def _toppra_speeds(path: JointPath, grid: np.ndarray, vmax: float, amax: float) -> np.ndarray | None:
    """toppra's time-optimal speeds along `path`'s curve at `grid`, from rest to rest; None where it
    finds none."""
    tp = _toppra()
    toppra, n = tp["toppra"], path.q.shape[1]
    limits = tp["limits"].get((n, vmax, amax))
    if limits is None:          # (built once: toppra's constructors format their arrays for its log)
        limits = tp["limits"][(n, vmax, amax)] = [
            toppra.constraint.JointVelocityConstraint(np.array([[-vmax, vmax]] * n)),
            toppra.constraint.JointAccelerationConstraint(np.array([[-amax, amax]] * n))]
    try:
        sd = toppra.algorithm.TOPPRA(limits, tp["curve"](path), gridpoints=grid).compute_parameterization(0.0, 0.0)[1]
    except Exception:       # (toppra's solvers raise several kinds)
        return None
    if sd is None or not np.all(np.isfinite(sd)) or len(sd) != len(grid):
        return None
    return np.maximum(np.asarray(sd, float), 0.0)


class JointLimiter:
    """The last stage before the servos: each joint follows its reference (the sampled path) exactly
    while the reference keeps within the speed and acceleration limits (JointPath's do), and otherwise
    ramps within them, a few ticks behind, then catches up (a replaced motion, rounding): whatever the
    reference does, no streamed command exceeds a limit. The catching up closes the gap no faster than
    braking at half the acceleration allows (v <= sqrt(a d)), the other half left for the reference."""

    def __init__(self, vmax: float, amax: float):
        self.vmax, self.amax = vmax, amax
        self.scale = 1.0                    # the driver's speed_scale, applied to both limits
        self._state: dict[str, list[float]] = {}   # joint -> [position, speed, reference, reference before]

    def position(self, name: str, default: float) -> float:
        st = self._state.get(name)
        return st[0] if st is not None else default

    def busy(self, joints: set[str] | None = None) -> bool:
        return any(joints is None or n in joints for n in self._state)

    def clear(self) -> None:
        self._state.clear()

    def start(self, name: str, position: float) -> None:
        """A path of this joint begins at `position` (where it is commanded, at rest if it was idle)."""
        self._state.setdefault(name, [position, 0.0, position, position])

    def step(self, ref: dict[str, float], dt: float) -> dict[str, float]:
        """One tick, `dt` after the last: each joint's command, given this tick's references."""
        vmax, amax = self.vmax * self.scale, self.amax * self.scale
        ok = 1 + 1e-6       # rounding
        dv_max = amax * dt
        for name, value in ref.items():
            st = self._state.setdefault(name, [value, 0.0, value, value])
            st[3], st[2] = st[2], value
        out = {}
        for name in list(self._state):
            q, v, r, r_before = self._state[name]
            v_pass = (r - q) / dt
            if abs(v_pass) <= vmax * ok and abs(v_pass - v) <= dv_max * ok:
                q, v = r, v_pass                    # the reference is within the limits: follow it exactly
            else:
                v_ref = (r - r_before) / dt if name in ref else 0.0
                e = r - q
                v_want = v_ref + float(np.sign(e)) * min(abs(e) / dt, float(np.sqrt(amax * abs(e))))
                v_want = float(np.clip(v_want, -vmax, vmax))
                v += float(np.clip(v_want - v, -dv_max, dv_max))
                q += v * dt
            out[name] = q
            if name not in ref and q == r and v == 0.0:
                del self._state[name]               # at rest on its goal
            else:
                self._state[name] = [q, v, r, r]
        return out


MIN_ARM_GAP_M = 0.04        # the two hands (fingertip, finger base, wrist) never closer than this
WORKSPACE_TOLERANCE_M = 0.001


class SafetyMonitor:
    """Every joint command streamed, checked on every control tick: its speed and acceleration against
    the joint limits, and the pose it commands (by forward kinematics): the fingertips inside the
    workspace box, the two hands apart; where the driver senses it, each finger's force against its
    cap. A command over a limit (beyond rounding) is counted and stops the motion."""

    TOLERANCE = 1.02

    def __init__(self, vmax: float, amax: float, tick: float, workspace: tuple[np.ndarray, np.ndarray] | None = None,
                 force_cap: float | None = None):
        self.vmax, self.amax, self.tick = vmax, amax, tick
        self.workspace, self.force_cap = workspace, force_cap
        self.violations = 0
        self.peak_speed = 0.0       # fractions of the limits
        self.peak_accel = 0.0
        self.peak_force = 0.0
        self.min_arm_gap = float("inf")     # m, over every pose checked
        self._last: dict[str, tuple] = {}     # joint -> (time, position, speed, interval) at its last command
        # A motion may begin where a limit is not met (the robot's start-up pose is below the box) and
        # come back within it, never go further out: arms still on their way in, the gap it began at.
        self._coming_in: dict[str, float] = {}     # arm -> how far outside the box its motion began (m)
        self._start_gap = float("inf")

    def _violation(self, why: str):
        self.violations += 1
        raise SafetyError(why)

    def _outside(self, tip: np.ndarray) -> float:
        """How far (m) `tip` is outside the workspace box, beyond the tolerance; 0 inside."""
        lo, hi = self.workspace
        return float(max(0.0, np.max(lo - tip), np.max(tip - hi)) - WORKSPACE_TOLERANCE_M) if self.workspace else 0.0

    @staticmethod
    def _gap(hands: dict[str, np.ndarray]) -> float:
        a, b = hands.values()
        return float(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)))

    def begin_pose(self, tips: dict[str, np.ndarray], hands: dict[str, np.ndarray]) -> None:
        """A motion starts from this pose (same arguments as `check_pose`)."""
        outside = {arm: self._outside(tip) for arm, tip in tips.items()}
        self._coming_in = {arm: out for arm, out in outside.items() if out > 0}
        gap = self._gap(hands) if len(hands) == 2 else float("inf")
        self._start_gap = gap if gap < MIN_ARM_GAP_M else float("inf")

    def check_pose(self, tips: dict[str, np.ndarray], hands: dict[str, np.ndarray]) -> None:
        """One tick's commanded pose: `tips` per arm (fingertips), `hands` per arm (N x 3 points along
        the hand, the fingertip included)."""
        if self.workspace is not None:
            for arm, tip in tips.items():
                out = self._outside(tip)
                if out <= 0:
                    self._coming_in.pop(arm, None)
                elif out > self._coming_in.get(arm, 0.0) + 1e-3:
                    self._violation(f"the {arm} fingertip was commanded to {np.round(tip, 3).tolist()} m, outside "
                                    "the workspace box; motion stopped")
        if len(hands) == 2:
            gap = self._gap(hands)
            if gap >= MIN_ARM_GAP_M:
                self._start_gap = float("inf")      # apart now: from here on the limit holds
            elif gap < self._start_gap - 1e-3:
                self._violation(f"the hands were commanded {gap * 1000:.0f} mm apart (at least "
                                f"{MIN_ARM_GAP_M * 1000:.0f}); motion stopped")
            self.min_arm_gap = min(self.min_arm_gap, gap)

    def check_force(self, forces: dict[str, float]) -> None:
        """The fingers' forces as sensed this tick (N)."""
        if self.force_cap is None:
            return
        for arm, force in forces.items():
            if abs(force) > self.force_cap * self.TOLERANCE:
                self._violation(f"the {arm} finger pushed with {abs(force):.2f} N (cap {self.force_cap:.2f} N)")
            self.peak_force = max(self.peak_force, abs(force) / self.force_cap)

    def check(self, q: dict[str, float], t: float) -> None:
        """Check one tick's commands (time `t`); they count only once they pass."""
        worst, seen = None, {}
        for name, value in q.items():
            prev = self._last.get(name)
            speed = accel = 0.0
            if prev is not None and t - prev[0] > 1e-9:
                dt, before, dt_before = t - prev[0], prev[2], prev[3]
                if dt > 3 * self.tick:      # not commanded for a while: it was at rest until this tick
                    dt, before, dt_before = self.tick, 0.0, self.tick
                speed = (value - prev[1]) / dt
                # (speeds are averages over their intervals: their change is over the midpoints)
                accel = (speed - before) / (0.5 * (dt + dt_before))
            fs, fa = abs(speed) / self.vmax, abs(accel) / self.amax
            seen[name] = (t, value, speed, fs, fa, dt if prev is not None else self.tick)
            if max(fs, fa) > self.TOLERANCE and worst is None:
                worst = (name, fs, fa)
        if worst is not None:
            name, fs, fa = worst
            which = (f"{fs * 100:.0f}% of its speed limit" if fs > self.TOLERANCE else
                     f"{fa * 100:.0f}% of its acceleration limit")
            self._violation(f"joint {name} was commanded at {which}; motion stopped")
        for name, (t_, value, speed, fs, fa, dt_) in seen.items():
            self._last[name] = (t_, value, speed, dt_)
            self.peak_speed, self.peak_accel = max(self.peak_speed, fs), max(self.peak_accel, fa)

    def start(self, q: dict[str, float], t: float) -> None:
        """Motions of these joints begin at `q` at time `t` (at rest, if they were not moving)."""
        for name, value in q.items():
            prev = self._last.get(name)
            if prev is None or t - prev[0] > 3 * self.tick:
                self._last[name] = (t, value, 0.0, self.tick)

    def forget(self) -> None:
        self._last.clear()

    def summary(self) -> dict:
        out = {"violations": self.violations, "peak_joint_speed": round(self.peak_speed, 3),
               "peak_joint_accel": round(self.peak_accel, 3),
               "min_arm_gap_mm": round(self.min_arm_gap * 1000, 1) if np.isfinite(self.min_arm_gap) else None}
        if self.force_cap is not None:
            out["peak_finger_force"] = round(self.peak_force, 3)
        return out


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
        self.incidents: list[dict] = []        # what the robot noticed and dealt with (`note`)
        self._commanded: dict[str, float] = {}     # the joint positions last streamed
        self._motion_clock = 0.0     # s: advances one control period per tick that streams a motion
        self._limiter = JointLimiter(model.velocity_limit, model.acceleration_limit)
        self.safety = SafetyMonitor(model.velocity_limit, model.acceleration_limit, self.control_dt,
                                    (model.workspace_min, model.workspace_max),
                                    model.press_force if self.senses_finger_force else None)
        # The points of each hand whose distance to the other hand's is watched (fingertip first).
        self._hand_frames = {arm: (spec.tip_frame, spec.end_frame, model.markers[arm].frame)
                             for arm, spec in model.arms.items()}
        self._pose_seed: dict[str, float] = {}   # joints no motion has streamed yet: where they were
        self._last_stamp: float | None = None

    @property
    def keystroke_overrun_m(self) -> float:
        """How far a pressing finger may have gone on past its key's actuation when the key-down is
        read (m): a control tick's travel, the key-down being read at the first tick after it. Where a
        press says a key's top is, the top may stand this much higher."""
        return self.model.press_speed * self.speed_scale * self.control_dt

    # Whether a finger stopped by a surface shows it (the press stalls): then the table can be found by
    # touch (calibrate.measure_table). The simulated finger's force-limited actuator does, and so do the
    # real arm's encoders (Thormang3Driver); a driver without either keeps the table height it was set up with.
    senses_contact: bool = False
    # Whether each tick reads the fingers' force (`_hw_finger_forces`): the simulated actuator's.
    senses_finger_force: bool = False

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

    def camera_frame(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """The head camera's current image, HxWx3 uint8 RGB; with `size` (W, H), brought to that size
        keeping the full horizontal field of view (rows are cropped evenly top and bottom, or added).
        A missing, black or frozen image is waited out (see `_usable`)."""
        return self._usable(lambda: self._hw_camera_frame(size))

    def camera_region(self, region: tuple[int, int, int, int], size: tuple[int, int]) -> np.ndarray:
        """The part (u0, v0, u1, v1), in pixels of a full camera frame, of the head camera's current image,
        area-resized to `size` (W, H). Parts outside the frame are black."""
        return self._usable(lambda: self._hw_camera_region(region, size))

    def _usable(self, grab) -> np.ndarray:
        """An image worth looking at. A camera can give none (a dropped frame), a black one (a lens cap,
        a sensor reset) or the same old image again (a hung driver: its time stamp stops moving); each is
        waited out for a while, then the job stops with the reason."""
        problem = None
        for _ in range(FRAME_TRIES):
            image, stamp = grab()
            if image is None:
                problem = "no image"
            elif stamp is not None and self._last_stamp is not None and stamp <= self._last_stamp \
                    and self.time() - stamp > STALE_IMAGE_S:
                problem = f"the same image again (time stamp {self.time() - stamp:.2f} s old)"
            elif np.count_nonzero(image[::4, ::4] >= BLACK_LEVEL) < 0.01 * image[::4, ::4].size:
                problem = "a black image"
            else:
                if stamp is not None:
                    self._last_stamp = stamp
                if problem is not None:
                    self.note(f"the camera gave {problem}; waited for a good image")
                return image
            self.advance(FRAME_RETRY_S)
        raise DriverError(f"the camera gave no usable image for {FRAME_TRIES * FRAME_RETRY_S:.1f} s ({problem})")

    def note(self, what: str, seconds: float | None = None) -> None:
        """Record something the robot noticed and dealt with (the run's JSON lists them); the same
        thing noticed again is counted on its first entry (with the `seconds` it cost, if given)."""
        for entry in self.incidents:
            if entry["what"] == what:
                entry["times"] += 1
                if seconds is not None:
                    entry["seconds"] = round(entry["seconds"] + seconds, 3)
                return
        self.incidents.append({"sim_time_s": round(self.time(), 3), "what": what, "times": 1,
                               **({"seconds": round(seconds, 3)} if seconds is not None else {})})

    @abc.abstractmethod
    def _hw_camera_frame(self, size: tuple[int, int] | None) -> tuple[np.ndarray | None, float | None]:
        """(the camera's latest image at `size`, or None if none came; its time stamp on the driver's clock)."""

    def _hw_camera_region(self, region, size) -> tuple[np.ndarray | None, float | None]:
        frame, stamp = self._hw_camera_frame(None)
        if frame is None:
            return None, stamp
        u0, v0, u1, v1 = map(int, region)
        h, w = frame.shape[:2]
        pad = max(0, -u0, -v0, u1 - w, v1 - h)
        if pad:
            frame = cv2.copyMakeBorder(frame, pad, pad, pad, pad, cv2.BORDER_CONSTANT)
        crop = frame[v0 + pad:v1 + pad, u0 + pad:u1 + pad]
        return cv2.resize(crop, tuple(size), interpolation=cv2.INTER_AREA), stamp

    def keystrokes(self) -> list[KeyEvent]:
        """Keystroke events since the last call (the keyboard's own report), oldest first; each is
        kept in `key_log` too, so a run stopped by a fault mid-press still knows what it typed."""
        events = self._hw_keystrokes()
        self.key_log.extend(events)
        return events

    def final_keystrokes(self) -> list[KeyEvent]:
        """After a stop: the events still on their way (a real keyboard's report lags a little)."""
        return self.keystrokes()

    def caps_lock_on(self) -> bool | None:
        """Whether the computer's Caps Lock is on now, as the keyboard's LED says; None where nothing tells
        (the simulated computer starts with it off, and keystrokes alone cannot tell)."""
        return None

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

    def _hw_in_air(self, arm: str, depth: float) -> None:
        """The next press's first `depth` (m) is in the air (see press). The simulated finger presses at
        its actuator's own speed throughout (this default: nothing changes)."""

    def _hw_lower(self, arm: str, extension: float) -> None:
        """Drive the press actuator to `extension` (m) at the press speed and hold it there, in the air
        (see lower); by default as a press towards that extension."""
        self._hw_press(arm, extension, self.model.press_force)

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
        frame = self.model.camera.frame
        return self.ik.frame_poses(self.joint_positions(), [frame])[frame]

    def marker_positions(self) -> dict[str, np.ndarray]:
        """Base-frame centres of the hands' calibration markers, by FK of the encoders."""
        at = self.ik.frame_positions(self.joint_positions(), [self.model.markers[arm].frame for arm in ARMS])
        return {arm: at[self.model.markers[arm].frame] for arm in ARMS}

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
        self._pose_seed = {n: current[n] for n in self.model.arm_joints}
        self.safety.begin_pose(*self._pose_points({**self._pose_seed, **self._commanded}))
        # From where each joint is commanded (an arm that lags its commands is not where it was told).
        start = {n: self._limiter.position(n, self._commanded.get(n, current[n])) for n in names}
        self._limiter.scale = self.speed_scale
        for n, value in start.items():
            self._limiter.start(n, value)
        self.safety.start(start, self._motion_clock)
        traj = JointPath([start] + list(waypoints), self.model.velocity_limit * self.speed_scale,
                         self.model.acceleration_limit * self.speed_scale, self._motion_clock, self.control_dt)
        self._trajectories = [t for t in self._trajectories if not set(t.names) & names] + [traj]
        return traj.duration

    def add_tick_hook(self, fn) -> None:
        """Call fn(driver) after every control tick (video recording, a stop asked for by a signal)."""
        self._tick_hooks.append(fn)

    def remove_tick_hook(self, fn) -> None:
        if fn in self._tick_hooks:
            self._tick_hooks.remove(fn)

    def motion_left(self, joints: set[str] | None = None) -> float:
        """Seconds (on the motions' own clock) until the running motion of any of `joints` (or of any
        joint) ends: 0 when none runs; one control period while the servos' limiter still catches up."""
        ends = [t.t0 + t.duration - self._motion_clock for t in self._trajectories
                if joints is None or set(t.names) & joints]
        left = max(ends, default=0.0)
        return max(left, self.control_dt) if self._limiter.busy(joints) and left <= 0 else max(left, 0.0)

    def moving(self, joints: set[str] | None = None) -> bool:
        """Whether a motion (of any of `joints`, or of any joint) is still running."""
        return any(joints is None or set(t.names) & joints for t in self._trajectories) or \
            self._limiter.busy(joints)

    def _stop_motion(self) -> None:
        """Drop every running motion (a stop: the caller decides where the joints are held; the next
        motion starts from rest)."""
        self._trajectories = []
        self._limiter.clear()
        self.safety.forget()

    def press(self, arm: str, force_fraction: float = 1.0, in_air_m: float = 0.0) -> None:
        """Extend the arm's press actuator with a force up to the cap (`force_fraction` of it), never
        below the dry-run floor. `in_air_m`: the first part of the stroke known to be in the air, above
        any key top (a typing press over a row whose tops its presses found): a driver whose presses are
        slow covers it faster (_hw_in_air)."""
        force = float(np.clip(force_fraction, 0.0, 1.0)) * self.model.press_force
        self._hw_in_air(arm, max(float(in_air_m), 0.0))
        self._hw_press(arm, self._stroke_limit(arm), force)

    def _stroke_limit(self, arm: str) -> float:
        """How far the arm's press actuator may extend: its stroke, no lower than the dry-run floor."""
        stroke = self.model.press_stroke
        if self.floor_z is not None:
            stroke = float(np.clip(self.tip_positions()[arm][2] - self.floor_z, 0.0, stroke))
        return stroke

    def lower(self, arm: str, extension: float) -> None:
        """Extend the arm's press actuator by `extension` (m) and hold it there: a finger waiting low over
        its key, above the key tops, for its turn to press (a press goes on from there). Never past the
        stroke or the dry-run floor."""
        self._hw_lower(arm, float(np.clip(extension, 0.0, self._stroke_limit(arm))))

    def hold_press(self, arm: str) -> None:
        """The pressed key is to be held (Shift): no deeper than it needs. The simulated finger's
        force-limited actuator rests on the key by itself."""

    def release(self, arm: str) -> None:
        self._hw_press(arm, 0.0, self.model.press_force)

    def advance(self, dt: float) -> None:
        """Let time pass in control ticks, streaming the current trajectory."""
        end = self.time() + dt - 1e-9
        while self.time() < end:
            if self._trajectories or self._limiter.busy():
                # Motions run on their own clock, one control period per tick streamed: a tick the
                # computer delivers late (the real robot's are uneven) slows the motion down a little
                # instead of making it jump to catch up.
                t_next = self._motion_clock + self.control_dt
                ref = {}
                for traj in self._trajectories:
                    ref.update(traj.sample(t_next))
                q = self._limiter.step(ref, self.control_dt)
                try:
                    self.safety.check(q, t_next)
                    self.safety.check_pose(*self._pose_points({**self._pose_seed, **self._commanded, **q}))
                except SafetyError:
                    self._stop_motion()
                    raise
                self._hw_set_joints(q)
                self._commanded.update(q)
                self._motion_clock = t_next
                self._trajectories = [t for t in self._trajectories if not t.done(t_next)]
            self._hw_advance(self.control_dt)
            if self.senses_finger_force:
                try:
                    self.safety.check_force(self._hw_finger_forces())
                except SafetyError:
                    self._stop_motion()
                    for arm in ARMS:
                        self.release(arm)
                    raise
            for hook in self._tick_hooks:
                hook(self)

    def _pose_points(self, q: dict[str, float]) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """The fingertips and the hands' watched points for joint positions `q` (FK)."""
        frames = [f for arm in ARMS for f in self._hand_frames[arm]]
        at = self.ik.frame_positions({n: q[n] for n in self.model.arm_joints if n in q}, frames)
        return ({arm: at[self._hand_frames[arm][0]] for arm in ARMS},
                {arm: np.array([at[f] for f in self._hand_frames[arm]]) for arm in ARMS})

    def _hw_finger_forces(self) -> dict[str, float]:
        """Each finger's force this tick (N), where `senses_finger_force`."""
        raise NotImplementedError

    def wait_motion(self, joints: set[str] | None = None, timeout: float = 10.0) -> None:
        start = self.time()
        while self.moving(joints):
            if self.time() - start > timeout:
                raise DriverError("motion did not finish in time")
            self.advance(self.control_dt)
