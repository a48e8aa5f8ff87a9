"""The real THORMANG3, over its ROS 1 interface (ROBOTIS framework), as the framework really works.

Read against robotis_controller's source (shared/reference/thormang3/ROS_INTERFACE.md): goal positions
on `/robotis/set_joint_states` reach the motors only in MotionModuleMode, and only for joints whose
module is "none" (in DirectControlMode the control loop never writes them: nothing would move). So:
1. connect and wait for `/robotis/present_joint_states` (the encoders, every 8 ms);
2. MotionModuleMode; `/robotis/base/ini_pose` and wait for `/robotis/movement_done` "base_init" (the
   framework's start-up: the base module takes every joint to its standing pose, the arms hanging
   along the body, below the table's top) where the arms hang below the table already; with a hand
   over the table (the pose the last run left) ini_pose would lower it through the table and keyboard,
   and it is left out (`ran_ini_pose`);
3. the head to typist's look-down pose through the head-control module ("head_control" done);
4. torso_y and the 14 arm joints to module "none" (service `/robotis/set_present_joint_ctrl_modules`,
   checked with `/robotis/get_present_joint_ctrl_modules`);
5. goal positions streamed every control cycle (8 ms) from typist's own IK; the present positions are
   watched: joint states older than STALE_S, a joint left more than MAX_LAG_RAD behind its goal for
   LAG_TIME_S, or a motion that has not arrived (SETTLE_TOL_RAD) SETTLE_TIME_S after its trajectory
   ended stop the motion and raise a DriverError (a move is done when the robot is there, not when
   its commands are);
6. on close, streaming stops and the joints go back to the base module, so the robot's GUI and motion
   modules work again.

The head camera is `/robotis/sensor/camera/image_raw` (sensor_msgs/Image); keystrokes come from the
keyboard's own report (`KeyInput`: `EvdevKeyInput` reads a Linux input device, `TopicKeyInput` the
framework emulator's topic). The stock robot has no press actuator and no wrist force sensor, so a
press lowers the fingertip along -z by IK, slowly (PRESS_SPEED_M_S) where it may meet a key and faster
in the air above (AIR_SPEED_M_S), up to the stroke, and stops the moment the keyboard reports the key.
Safety (joint limits, workspace, speed, a dry-run floor) is the base class's, as in the simulator. The
transport is `drivers/ros/bus.py` (rospy on the robot's ROS network).

Tested end to end over real ROS 1 against `typist.emulator`, a framework emulator on the PyBullet
THORMANG3 (tests/test_ros_e2e.py, .ci/ros-e2e); not yet on the robot itself.
"""
from __future__ import annotations

import base64
import threading
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from ..keyboard import Keyboard
from ..robot_model import ARMS, RobotModel, load_robot
from .base import Driver, DriverError, KeyEvent, fit_frame
from .key_codes import key_reports

CONTROL_DT = 0.008          # the framework's control cycle
USB_POLL_S = 0.008          # a full-speed USB keyboard's slowest polling interval (125 Hz)
STALE_S = 0.25              # joint states older than this (31 cycles) stop the motion
SETTLE_TOL_RAD = 0.003      # a motion has arrived when every joint is this close to its goal (~1 mm at a tip) ...
SETTLE_TIME_S = 1.0         # ... within this long after its trajectory ends, or the motion is stopped
MAX_LAG_RAD = 0.35          # a joint this far behind its goal while moving ...
LAG_TIME_S = 0.5            # ... for this long is not following: the motion is stopped
PRESS_SPEED_M_S = 0.05      # the arm's own descent for a press: slow, since it stops only when the keystroke
                            # arrives (a few control cycles of lag), and it pushes on the key until then
AIR_SPEED_M_S = 0.15        # the fingertip's fastest vertical speed where it meets nothing: the part of a press
                            # above the key tops its presses found (Driver.press's in_air_m), a finger lowered
                            # to wait over its key, and every finger's way back up ...
AIR_ACCEL_M_S2 = 3.0        # ... and every change of the fingertip's speed in a press at most this (0.5-0.7
                            # of the joints' acceleration limits over the keys)
START_TIMEOUT_S = 10.0      # the base module's ini_pose takes 4 s; the head's move about 1-3 s
FRESH_IMAGE_TIMEOUT_S = 1.0
HOLD_PAST_M = 0.0015        # a held key (Shift) is held this much deeper than where it registered
RETRACT_WATCH_S = 0.5       # after a press, the measured fingertip counts until it is back up ...
TRACKING_DEADBAND_M = 0.001  # ... beyond the arm's steady tracking error (SETTLE_TOL_RAD is about 1 mm)
BLOCKED_M = 0.004           # a pressing fingertip this far above its commanded descent (by the encoders) is blocked
KEY_GRACE_S = 0.3           # after a stop, keystrokes still in flight from the keyboard are waited for
STREAMING_MODULE = "none"
HOME_MODULE = "base_module"


class RosBus(Protocol):
    """The few ROS operations the driver needs, messages as dicts (drivers/ros/bus.py: RospyBus)."""

    def publish(self, topic: str, msg_type: str, msg: dict, wait: bool = False) -> None: ...
    def subscribe(self, topic: str, msg_type: str, callback: Callable[[dict], None]) -> None: ...
    def call(self, service: str, srv_type: str, request: dict) -> dict: ...
    def close(self) -> None: ...
    def now(self) -> float: ...                   # ROS time (s): the robot's clock
    def sleep(self, seconds: float) -> None: ...  # on that clock


class KeyInput(Protocol):
    def poll(self) -> list[tuple[str, bool, float]]:
        """(the key as `key_reports` reads it, down?, time on this driver's clock) since the last poll."""

    # Optional: `caps_lock() -> bool | None`, the keyboard's Caps Lock LED (None: cannot tell).


LIST_DEVICES = "its input device is listed by `ls -l /dev/input/by-id/`"


class EvdevKeyInput:
    """Key events from a Linux input device (the keyboard the robot types on)."""

    def __init__(self, device_path: str, clock: Callable[[], float]):
        try:
            import evdev
        except ImportError as e:
            raise DriverError("reading the keyboard needs evdev: pip install -e '.[robot]'") from e
        self._evdev = evdev
        try:
            self.device = evdev.InputDevice(device_path)
        except OSError as e:
            raise DriverError(f"cannot read the keyboard at {device_path} ({e.strerror or e}); {LIST_DEVICES}, "
                              "and reading it needs the 'input' group") from None
        # A wrong device (a mouse, the power button) would report nothing: presses typed on the real
        # keyboard would all look like misses.
        keys = set(self.device.capabilities().get(evdev.ecodes.EV_KEY, []))
        if not {evdev.ecodes.KEY_A, evdev.ecodes.KEY_L} <= keys:
            raise DriverError(f"{device_path} ({self.device.name}) is not a keyboard: it has no A and L keys; "
                              f"{LIST_DEVICES}")
        self.clock = clock

    def poll(self):
        out = []
        try:
            for ev in self.device.read():
                if ev.type == self._evdev.ecodes.EV_KEY and ev.value in (0, 1):
                    code = self._evdev.ecodes.KEY.get(ev.code, "")
                    if isinstance(code, list):      # (codes with two names: the first)
                        code = code[0]
                    if code:
                        out.append((code, ev.value == 1, self.clock()))
        except BlockingIOError:
            pass
        return out

    def caps_lock(self) -> bool | None:
        """The keyboard's Caps Lock LED: the computer's Caps Lock, which keystrokes alone cannot tell.
        None for a keyboard with no such LED (its light would read off whatever the computer's Caps
        Lock: typing would take a Caps Lock that worked for one the computer ignores)."""
        ecodes = self._evdev.ecodes
        try:
            if ecodes.LED_CAPSL not in self.device.capabilities().get(ecodes.EV_LED, []):
                return None
            return ecodes.LED_CAPSL in self.device.leds()
        except OSError:
            return None


def decode_image(msg: dict) -> np.ndarray:
    """sensor_msgs/Image (its data as bytes, or base64 text as JSON bridges send it) -> HxWx3 uint8 RGB."""
    h, w, enc = int(msg["height"]), int(msg["width"]), msg["encoding"]
    data = msg["data"]
    raw = np.frombuffer(base64.b64decode(data) if isinstance(data, str) else bytes(data), np.uint8)
    step = int(msg.get("step") or 0)
    channels = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}.get(enc)
    if channels is None:
        raise DriverError(f"camera encoding '{enc}' is not supported (rgb8, bgr8, rgba8, bgra8, mono8)")
    row = step or w * channels
    img = raw[: h * row].reshape(h, row)[:, : w * channels].reshape(h, w, channels)
    if enc.startswith("bgr"):
        img = img[:, :, 2::-1]
    elif enc == "mono8":
        img = np.repeat(img, 3, axis=2)
    else:
        img = img[:, :, :3]
    return np.ascontiguousarray(img)


@dataclass
class _Press:
    target: float = 0.0        # commanded descent (m)
    depth: float = 0.0         # current commanded descent (m)
    speed: float = 0.0         # its rate at the last tick (m/s, down positive)
    in_air: float = 0.0        # above this descent no key can be met (m; Driver.press's in_air_m)
    last_down: float = -1e9    # when the descent was last above zero (driver clock)
    torso_free: bool = False   # this press turns the torso too (see _descend)


@dataclass
class LinkStats:
    """What the link to the robot did, for bring-up and for the run's report."""
    joint_states: list[float] = field(default_factory=list)     # receipt times (s, driver clock)
    images: list[float] = field(default_factory=list)
    latencies: list[float] = field(default_factory=list)        # a command -> its echo on goal_joint_states (s)
    lags: list[float] = field(default_factory=list)             # largest |present - commanded| per tick in motion

    def summary(self) -> dict:
        def rate(times):
            span = times[-1] - times[0] if len(times) > 2 else 0.0
            return round((len(times) - 1) / span, 1) if span > 0 else None

        def stat(values, fn):
            return round(float(fn(values)), 4) if values else None
        return {"joint_state_hz": rate(self.joint_states), "camera_fps": rate(self.images),
                "command_latency_ms": stat([v * 1000 for v in self.latencies], np.median),
                "lag_rad_mean": stat(self.lags, np.mean), "lag_rad_max": stat(self.lags, np.max)}


class Thormang3Driver(Driver):
    """The driver interface on the real robot (or its emulator). Time is the bus's, ROS time (wall time
    on the robot, the emulator's simulated clock in its tests), unless `clock` and `sleep` are given;
    commands stream every 8 ms of it. Connecting runs the framework's start-up (see the module's text)."""

    control_dt = CONTROL_DT
    # No force sensor, but a finger stopped by a surface shows in the encoders: its fingertip stays
    # BLOCKED_M above the descent commanded, and the press stalls (_descend). So the table is found by
    # touch, as in the simulator, instead of trusted to robot.yaml's height.
    senses_contact = True

    @property
    def keystroke_overrun_m(self) -> float:
        # The finger descends by IK at PRESS_SPEED_M_S; the keyboard reports to its USB host at its own
        # polling interval, and the next control tick reads it.
        return PRESS_SPEED_M_S * self.speed_scale * (CONTROL_DT + USB_POLL_S)

    def __init__(self, bus: RosBus, keyboard: Keyboard, key_input: KeyInput, model: RobotModel | None = None,
                 sleep: Callable[[float], None] | None = None, clock: Callable[[], float] | None = None,
                 state_timeout: float = 3.0, start_timeout: float = START_TIMEOUT_S):
        super().__init__(model or load_robot())
        self.setup_id = "thormang3"         # its camera calibration file survives restarts
        self.bus, self.keyboard, self.key_input = bus, keyboard, key_input
        self._sleep, self._clock = sleep or bus.sleep, clock or bus.now
        self._t0 = self._clock()
        self._lock = threading.Lock()
        self._present: dict[str, float] = {}
        self._state_time = -1.0
        self._image: dict | None = None
        self._image_time = -1.0
        self._done: list[str] = []          # /robotis/movement_done, in order
        self._press = {arm: _Press() for arm in ARMS}
        self._key_for = key_reports(keyboard)
        self._streamed = list(self.model.arm_joints)
        self._off_since: dict[str, float] = {}     # joints far behind their goals, since when
        self._sent: tuple[float, np.ndarray] | None = None     # a command waiting for its echo, and when it left
        self._q_sent: dict[str, float] = {}                     # the goals last streamed
        self._halted = False
        self.stats = LinkStats()
        bus.subscribe("/robotis/present_joint_states", "sensor_msgs/JointState", self._on_joints)
        bus.subscribe("/robotis/goal_joint_states", "sensor_msgs/JointState", self._on_goals)
        bus.subscribe("/robotis/sensor/camera/image_raw", "sensor_msgs/Image", self._on_image)
        bus.subscribe("/robotis/movement_done", "std_msgs/String", self._on_done)
        self._wait(lambda: self._present, state_timeout, "no /robotis/present_joint_states from the robot")
        self._start_up(start_timeout)

    # -- start-up and shut-down ---------------------------------------------------------------------
    def _wait(self, ready: Callable[[], object], timeout: float, failure: str) -> None:
        deadline = self._clock() + timeout
        while not ready():
            if self._clock() > deadline:
                raise DriverError(failure)
            self._sleep(0.01)

    def _wait_done(self, wanted: str, failed: str, timeout: float, what: str) -> None:
        def seen():
            with self._lock:
                if failed in self._done:
                    raise DriverError(f"the robot refused {what} ({failed})")
                return wanted in self._done
        self._wait(seen, timeout, f"the robot did not finish {what} in {timeout:g} s")

    def _set_modules(self, joints: list[str], module: str) -> None:
        """Hand `joints` to `module`, and check that the framework did."""
        self.bus.call("/robotis/set_present_joint_ctrl_modules", "robotis_controller_msgs/SetJointModule",
                      {"joint_name": joints, "module_name": [module] * len(joints)})
        owners = self.bus.call("/robotis/get_present_joint_ctrl_modules", "robotis_controller_msgs/GetJointModule",
                               {"joint_name": joints})
        got = dict(zip(owners["joint_name"], owners["module_name"]))
        wrong = [j for j in joints if got.get(j) != module]
        if wrong:
            raise DriverError(f"the robot did not hand {', '.join(wrong)} to {module!r} "
                              f"(they belong to {', '.join(sorted({str(got.get(j)) for j in wrong}))})")

    def _start_up(self, timeout: float) -> None:
        bus = self.bus
        bus.publish("/robotis/set_control_mode", "std_msgs/String", {"data": "MotionModuleMode"}, wait=True)
        # The encoders' fingertips against the table's height as set up: hanging below it, ini_pose moves
        # them nowhere new; over it, ini_pose would sweep them down through whatever stands on the table.
        self.ran_ini_pose = all(tip[2] < self.table_z for tip in self.tip_positions().values())
        if self.ran_ini_pose:
            bus.publish("/robotis/base/ini_pose", "std_msgs/String", {"data": "ini_pose"}, wait=True)
            self._wait_done("base_init", "base_init_failed", timeout, "its initial pose (/robotis/base/ini_pose)")
        head = list(self.model.head_joints)
        self._set_modules(head, "head_control_module")
        bus.publish("/robotis/head_control/set_joint_states", "sensor_msgs/JointState",
                    {"name": head, "position": [float(self.model.head_pose[j]) for j in head]}, wait=True)
        self._wait_done("head_control", "head_control_failed", timeout, "aiming the head")
        with self._lock:
            self._q_cmd = {n: self._present[n] for n in self._streamed}
        # The stream's publisher connects before the joints are handed over (a new one drops what it sends
        # until the framework has subscribed).
        self._send_goals(self._q_cmd, wait=True)
        self._set_modules(self._streamed, STREAMING_MODULE)

    def close(self) -> None:
        """Stop streaming and hand the joints back to the base module (best effort: the link may be down)."""
        try:
            self.bus.call("/robotis/set_present_joint_ctrl_modules", "robotis_controller_msgs/SetJointModule",
                          {"joint_name": self._streamed, "module_name": [HOME_MODULE] * len(self._streamed)})
        except DriverError:
            pass
        finally:
            self.bus.close()

    # -- bus callbacks ------------------------------------------------------------------------------
    def _on_joints(self, msg: dict) -> None:
        now = self._clock()
        with self._lock:
            self._present.update(zip(msg["name"], (float(v) for v in msg["position"])))
            self._state_time = now
        self.stats.joint_states.append(now)

    def _on_goals(self, msg: dict) -> None:
        sent = self._sent
        if sent is None:
            return
        now = self._clock()
        goals = dict(zip(msg["name"], msg["position"]))
        if np.allclose([goals.get(n, np.nan) for n in self._streamed], sent[1], atol=1e-9):
            self.stats.latencies.append(now - sent[0])
            self._sent = None
        elif now - sent[0] > 1.0:       # lost, or overtaken by a later command: measure another one
            self._sent = None

    def _on_image(self, msg: dict) -> None:
        now = self._clock()
        with self._lock:
            self._image, self._image_time = msg, now
        self.stats.images.append(now)

    def _on_done(self, msg: dict) -> None:
        with self._lock:
            self._done.append(msg["data"])

    # -- sensing ------------------------------------------------------------------------------------
    def time(self) -> float:
        return self._clock() - self._t0

    def joint_positions(self) -> dict[str, float]:
        with self._lock:
            q = dict(self._present)
        for arm in ARMS:
            q[self.model.arms[arm].press_joint] = self._press[arm].depth
        return q

    def press_extension(self, arm: str) -> float:
        """How far below its rest point the fingertip is: as commanded, or as measured (FK of the
        encoders) where the arm is further down, as on its way back up (it follows a few cycles late),
        so a finger is clear of the keys only once it truly is, before the arm moves sideways."""
        commanded = self._press[arm].depth
        if commanded <= 0 and not self._pressed_recently(arm):
            return 0.0
        rest = self.ik.tip_positions({n: self._q_cmd[n] for n in self.model.arm_joints})[arm]
        return max(commanded, self._measured_descent(arm, rest) - TRACKING_DEADBAND_M)

    def _pressed_recently(self, arm: str) -> bool:
        return self.time() - self._press[arm].last_down < RETRACT_WATCH_S

    def tip_positions(self, pressing: bool = False) -> dict[str, np.ndarray]:
        """The press is made by the arm itself: FK of the encoders is already the pressing point;
        the rest point (`pressing=False`) is where the tip returns to, the descent above it."""
        q = self.joint_positions()
        tips = self.ik.tip_positions({n: q[n] for n in self.model.arm_joints})
        if not pressing:
            tips = {arm: tips[arm] + np.array([0, 0, self._press[arm].depth]) for arm in ARMS}
        return tips

    def _hw_camera_frame(self, size: tuple[int, int] | None = None):
        """An image the camera took after this call began (at 10 Hz an older one may show the arms
        where they were a moment ago)."""
        asked = self._clock()
        self._wait(lambda: self._image_time > asked, FRESH_IMAGE_TIMEOUT_S,
                   "no new image from /robotis/sensor/camera/image_raw")
        with self._lock:
            msg = self._image
        return fit_frame(decode_image(msg), size), None     # (freshness is checked above, on arrival)

    def hold_press(self, arm: str) -> None:
        # A stiff arm pushed on to the stroke's end would drive the held key into its stop, hard: it
        # goes on only a little past where the key registered, to keep it well past its actuation point.
        pr = self._press[arm]
        pr.target = min(pr.target, pr.depth + HOLD_PAST_M)

    def caps_lock_on(self) -> bool | None:
        read = getattr(self.key_input, "caps_lock", None)
        return read() if read is not None else None

    def _hw_keystrokes(self) -> list[KeyEvent]:
        events = []
        for ref, down, t in self.key_input.poll():
            key = self._key_for(ref)
            if key is not None:
                events.append(KeyEvent(key.index, key.name, down, t))
        return events

    def final_keystrokes(self) -> list[KeyEvent]:
        self._sleep(KEY_GRACE_S)
        return self.keystrokes()

    # -- acting -------------------------------------------------------------------------------------
    def _hw_set_joints(self, q: dict[str, float]) -> None:
        self._q_cmd.update(q)

    def _hw_press(self, arm: str, extension: float, force: float) -> None:
        # No force control on the stock arm: a zero force means "do not push" (stay at the rest point).
        self._press[arm].target = extension if force > 0 else 0.0

    def _hw_in_air(self, arm: str, depth: float) -> None:
        self._press[arm].in_air = depth

    def _hw_lower(self, arm: str, extension: float) -> None:
        # A finger lowered to wait over its key stops above the key tops: all of its way is in the air.
        self._press[arm].target = self._press[arm].in_air = extension

    def _descend(self) -> dict[str, float]:
        """Advance each press by one tick (_step_descent); joint targets lowering those tips."""
        q = {}
        rest = None
        for arm in ARMS:
            pr = self._press[arm]
            if pr.depth <= 1e-6 and pr.target > 0:        # a press begins: can the torso stay?
                rest = rest or self.ik.tip_positions(self._q_cmd)
                pr.torso_free = not self._reaches_locked(arm, rest[arm] - np.array([0, 0, pr.target]))
            elif pr.target > pr.depth > max(BLOCKED_M, pr.in_air):
                # No force sensor: a finger that met something not a key (the case, a gap between keys,
                # the table) shows as its encoders' fingertip staying above the descent commanded. The
                # press stops deepening where the finger is (it pushed on to its 25 mm stroke's end,
                # as hard as the servos' position error made it), and press_once sees it stall.
                rest = rest or self.ik.tip_positions(self._q_cmd)
                reached = self._measured_descent(arm, rest[arm])
                if pr.depth - reached > BLOCKED_M:
                    pr.target = pr.depth = reached + TRACKING_DEADBAND_M
                    pr.speed = 0.0
            self._step_descent(pr)
            if pr.depth > 0:
                pr.last_down = self.time()
        pressing = [a for a in ARMS if self._press[a].depth > 1e-6]
        if pressing:
            rest = rest or self.ik.tip_positions(self._q_cmd)
            targets = {a: rest[a] - np.array([0, 0, self._press[a].depth]) for a in pressing}
            for a, t in targets.items():
                self.check_tip(a, t)
            # The torso stays as it is (an arm holding a key down must not be swept off it), unless a
            # press's stroke is out of reach that way: a hover at the edge of the arm's reach, a key
            # across the split (the left arm's 'h' after 't' was 0.2 mm short 1.6 mm down, and typing
            # stopped). That press turns the torso a little with its descent, from its first tick so
            # that nothing jumps, and the IK holds the other tip where it is commanded.
            free = any(self._press[a].torso_free for a in pressing)
            sol = self.ik.solve_or_raise(targets, self._q_cmd, lock_torso=not free)
            moved = ARMS if free else pressing
            q = {j: sol.q[j] for a in moved for j in self.model.arms[a].joints}
            if free:
                q[self.model.torso_joint] = sol.q[self.model.torso_joint]
        return q

    def _step_descent(self, pr: _Press) -> None:
        """One tick of a press's descent (or its way back up) towards its target: at most the press speed
        where a key may be met, faster in the air (above `in_air` going down, and every way up), at most
        AIR_SPEED_M_S; every change of speed at AIR_ACCEL_M_S2 or less, to a stop at the target as to
        the press speed by the end of the air. (A press used to start, stop and turn at the key with a
        step of the press speed in one tick: 2-2.9 times the joints' acceleration limits, by the commands
        on a fake bus, over the keys; now at most 0.7 times.)"""
        dt, scale = self.control_dt, self.speed_scale
        slow, fast, accel = PRESS_SPEED_M_S * scale, AIR_SPEED_M_S * scale, AIR_ACCEL_M_S2 * scale

        def braking(room: float, end: float) -> float:
            # The fastest speed this tick from which what is left of `room` after it still slows to `end`
            # (v = sqrt(end^2 + 2 a (room - v dt))).
            return float(np.sqrt((accel * dt) ** 2 + end ** 2 + 2 * accel * max(room, 0.0)) - accel * dt)
        if pr.target >= pr.depth:
            room = pr.in_air - pr.depth       # of air left below the finger (none: press speed)
            cap = min(fast, braking(room, slow)) if room > 0 else slow
            cap = min(cap, braking(pr.target - pr.depth, accel * dt))
        else:       # (to a stop from one tick's change of speed: braking to none would never arrive)
            cap = -min(fast, braking(pr.depth - pr.target, accel * dt))
        step = float(np.clip(cap, pr.speed - accel * dt, pr.speed + accel * dt)) * dt
        before, depth = pr.depth, pr.depth + step
        if step > 0 and before <= pr.target:        # (braking away from the target, no clamp: the way
            depth = min(depth, pr.target)           # on past a key that has just registered)
        elif step < 0 and before >= pr.target:
            depth = max(depth, pr.target)
        pr.depth = max(float(depth), 0.0)
        pr.speed = (pr.depth - before) / dt

    def _measured_descent(self, arm: str, rest: np.ndarray) -> float:
        """How far below `rest` the encoders put `arm`'s fingertip (FK of the present joints)."""
        with self._lock:
            present = dict(self._present)
        here = self.ik.tip_positions({n: present.get(n, self._q_cmd[n]) for n in self.model.arm_joints})[arm]
        return float(rest[2] - here[2])

    def _reaches_locked(self, arm: str, bottom: np.ndarray) -> bool:
        """Whether `arm`'s fingertip reaches `bottom` (its press's full descent) with the torso held."""
        sol = self.ik.solve({arm: bottom}, self._q_cmd, lock_torso=True)
        return self.ik.converged(sol)

    def _halt(self, why: str, present_known: bool = True) -> None:
        """Stop, then raise. The goal becomes where the robot is (its present positions) or, when its
        joint states stopped and that is unknown, what it was last told; an arm that was pressing lifts
        back to where its press began, so a stopped finger never rests on (and keeps typing) a key."""
        with self._lock:
            present = dict(self._present) if present_known else {}
        here = {n: present.get(n, self._q_cmd[n]) for n in self._streamed}
        for arm, pr in self._press.items():
            if pr.depth > 0:
                here.update({j: self._q_cmd[j] for j in self.model.arms[arm].joints})
            pr.target = pr.depth = pr.speed = 0.0
        self._stop_motion()
        self._q_cmd.update(here)
        self._commanded.update(here)
        try:
            self._send_goals(here)
        except DriverError:
            pass
        self._halted = True
        raise DriverError(why)

    def _errors(self, q: dict[str, float]) -> dict[str, float]:
        with self._lock:
            present = dict(self._present)
        return {name: abs(present.get(name, goal) - goal) for name, goal in q.items()}

    def _watch(self, q: dict[str, float], now: float) -> None:
        """The robot's feedback every cycle: fresh joint states, and no joint left far behind its goal."""
        with self._lock:
            age = now - self._state_time
        if age > STALE_S:
            self._halt(f"the robot's joint states stopped ({age:.2f} s without /robotis/present_joint_states); "
                       "motion stopped", present_known=False)
        errors = self._errors(q)
        for name, err in errors.items():
            if err <= MAX_LAG_RAD:
                self._off_since.pop(name, None)
            elif now - self._off_since.setdefault(name, now) > LAG_TIME_S:
                self._halt(f"joint {name} does not follow its goal ({err:.3f} rad behind for {LAG_TIME_S:g} s); "
                           "motion stopped")
        if self.moving() or any(pr.depth > 0 for pr in self._press.values()):
            self.stats.lags.append(max(errors.values()))

    def wait_motion(self, joints: set[str] | None = None, timeout: float = 10.0) -> None:
        """The trajectory's end, and then the robot's arrival: every joint within SETTLE_TOL_RAD of its
        goal (the arm follows its commands a few cycles late), or the motion is stopped."""
        super().wait_motion(joints, timeout)
        deadline = self.time() + SETTLE_TIME_S
        while True:
            goals = self._q_sent or self._q_cmd       # what was sent: a held press's arm is below its rest point
            errors = self._errors({n: v for n, v in goals.items() if joints is None or n in joints})
            name = max(errors, key=errors.get)
            if errors[name] <= SETTLE_TOL_RAD:
                return
            if self.time() > deadline:
                self._halt(f"joint {name} did not reach its goal ({errors[name]:.3f} rad off "
                           f"{SETTLE_TIME_S:g} s after its motion); motion stopped")
            self.advance(self.control_dt)

    def _send_goals(self, q: dict[str, float], wait: bool = False) -> None:
        self.bus.publish("/robotis/set_joint_states", "sensor_msgs/JointState",
                         {"name": list(q), "position": [float(v) for v in q.values()]}, wait=wait)

    def _hw_advance(self, dt: float) -> None:
        if self._halted:
            raise DriverError("the robot was stopped after a fault; reconnect to go on")
        ticks = max(1, round(dt / self.control_dt))
        for _ in range(ticks):
            start = self._clock()
            q = {**self._q_cmd, **self._descend()}
            self._q_sent = q
            self._send_goals(q)
            if self._sent is None:
                self._sent = (start, np.array([q[n] for n in self._streamed]))
            self._watch(q, start)
            rest = self.control_dt - (self._clock() - start)
            if rest > 0:
                try:
                    self._sleep(rest)
                except DriverError as e:      # the robot's clock stopped: nothing it reports is current
                    self._halt(f"{e}; motion stopped", present_known=False)
