"""The real THORMANG3, over its ROS 1 interface (robotis_framework) through a rosbridge websocket.

What it uses (shared/reference/thormang3/ROS_INTERFACE.md):
- `/robotis/set_control_mode` <- "DirectControlMode", then `/robotis/set_joint_states` (JointState,
  rad) streamed every control tick (the framework's cycle is 8 ms) with typist's own IK; the
  manipulation module's 2-s minimum-jerk moves are far too slow for typing.
- `/robotis/present_joint_states` -> the encoders.
- `/robotis/sensor/camera/image_raw` (sensor_msgs/Image, the head C920) -> camera frames.
- The keyboard's own report: key events from the computer the keyboard is plugged into
  (`KeyInput`; `EvdevKeyInput` reads a Linux input device).

The stock robot has no press actuator and no wrist force sensor, so a press lowers the fingertip
along -z by IK, at the press speed, up to the stroke, and stops the moment the keyboard reports the
key; the force is bounded by the Dynamixels' current limits, not measured. Safety (joint limits,
workspace, speed) is the base class's, as in the simulator.

This driver has been tested against a simulated bus (tests/test_thormang3_driver.py), not yet on the
robot. Install its dependencies with `pip install -e '.[robot]'`.
"""
from __future__ import annotations

import base64
import threading
import time as _time
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from ..keyboard import Keyboard
from ..robot_model import ARMS, RobotModel, load_robot
from .base import Driver, DriverError, KeyEvent, fit_frame

CONTROL_DT = 0.008


class RosBus(Protocol):
    """The few rosbridge operations the driver needs."""

    def publish(self, topic: str, msg_type: str, msg: dict) -> None: ...
    def subscribe(self, topic: str, msg_type: str, callback: Callable[[dict], None]) -> None: ...
    def close(self) -> None: ...


class KeyInput(Protocol):
    def poll(self) -> list[tuple[str, bool, float]]:
        """(key name as typist names keys, down?, time on this driver's clock) since the last poll."""


class RoslibpyBus:
    """RosBus over rosbridge v2 with roslibpy."""

    def __init__(self, host: str, port: int = 9090, timeout: float = 5.0):
        try:
            import roslibpy
        except ImportError as e:
            raise DriverError("the real-robot driver needs roslibpy: pip install -e '.[robot]'") from e
        self._roslibpy = roslibpy
        self.ros = roslibpy.Ros(host=host, port=port)
        self.ros.run(timeout=timeout)
        if not self.ros.is_connected:
            raise DriverError(f"no rosbridge at ws://{host}:{port}")
        self._topics = {}

    def _topic(self, name, msg_type):
        if name not in self._topics:
            self._topics[name] = self._roslibpy.Topic(self.ros, name, msg_type)
        return self._topics[name]

    def publish(self, topic, msg_type, msg):
        self._topic(topic, msg_type).publish(self._roslibpy.Message(msg))

    def subscribe(self, topic, msg_type, callback):
        self._topic(topic, msg_type).subscribe(callback)

    def close(self):
        for t in self._topics.values():
            if t.is_advertised:
                t.unadvertise()
        self.ros.terminate()


# Linux input key codes (linux/input-event-codes.h) of the keys typist types with, by typist's names.
EVDEV_NAMES = {
    **{f"KEY_{c.upper()}": c for c in "abcdefghijklmnopqrstuvwxyz1234567890"},
    "KEY_SPACE": "space", "KEY_ENTER": "enter", "KEY_TAB": "tab", "KEY_BACKSPACE": "backspace",
    "KEY_LEFTSHIFT": "shift", "KEY_RIGHTSHIFT": "shift", "KEY_MINUS": "-", "KEY_EQUAL": "=",
    "KEY_LEFTBRACE": "[", "KEY_RIGHTBRACE": "]", "KEY_BACKSLASH": "\\", "KEY_SEMICOLON": ";",
    "KEY_APOSTROPHE": "'", "KEY_GRAVE": "`", "KEY_COMMA": ",", "KEY_DOT": ".", "KEY_SLASH": "/",
}


class EvdevKeyInput:
    """Key events from a Linux input device (the keyboard the robot types on)."""

    def __init__(self, device_path: str, clock: Callable[[], float]):
        try:
            import evdev
        except ImportError as e:
            raise DriverError("reading the keyboard needs evdev: pip install -e '.[robot]'") from e
        self._evdev = evdev
        self.device = evdev.InputDevice(device_path)
        self.clock = clock

    def poll(self):
        out = []
        try:
            for ev in self.device.read():
                if ev.type == self._evdev.ecodes.EV_KEY and ev.value in (0, 1):
                    name = EVDEV_NAMES.get(self._evdev.ecodes.KEY.get(ev.code, ""))
                    if name:
                        out.append((name, ev.value == 1, self.clock()))
        except BlockingIOError:
            pass
        return out


def decode_image(msg: dict) -> np.ndarray:
    """sensor_msgs/Image (as rosbridge sends it, data base64) -> HxWx3 uint8 RGB."""
    h, w, enc = int(msg["height"]), int(msg["width"]), msg["encoding"]
    data = msg["data"]
    raw = np.frombuffer(base64.b64decode(data) if isinstance(data, str) else bytes(data), np.uint8)
    step = int(msg.get("step") or 0)
    channels = {"rgb8": 3, "bgr8": 3, "mono8": 1}.get(enc)
    if channels is None:
        raise DriverError(f"camera encoding '{enc}' is not supported (rgb8, bgr8, mono8)")
    row = step or w * channels
    img = raw[: h * row].reshape(h, row)[:, : w * channels].reshape(h, w, channels)
    if enc == "bgr8":
        img = img[:, :, ::-1]
    elif enc == "mono8":
        img = np.repeat(img, 3, axis=2)
    return np.ascontiguousarray(img)


@dataclass
class _Press:
    target: float = 0.0        # commanded descent (m)
    depth: float = 0.0         # current commanded descent (m)


class Thormang3Driver(Driver):
    """The driver interface on the real robot. Time is wall time; commands stream at 125 Hz."""

    control_dt = CONTROL_DT

    def __init__(self, bus: RosBus, keyboard: Keyboard, key_input: KeyInput, model: RobotModel | None = None,
                 sleep: Callable[[float], None] = _time.sleep, clock: Callable[[], float] = _time.monotonic,
                 state_timeout: float = 3.0):
        super().__init__(model or load_robot())
        self.setup_id = "thormang3"         # its camera calibration file survives restarts
        self.bus, self.keyboard, self.key_input = bus, keyboard, key_input
        self._sleep, self._clock = sleep, clock
        self._t0 = clock()
        self._lock = threading.Lock()
        self._present: dict[str, float] = {}
        self._image: dict | None = None
        self._press = {arm: _Press() for arm in ARMS}
        self._names = {k.name: k for k in keyboard.keys}
        bus.subscribe("/robotis/present_joint_states", "sensor_msgs/JointState", self._on_joints)
        bus.subscribe("/robotis/sensor/camera/image_raw", "sensor_msgs/Image", self._on_image)
        deadline = clock() + state_timeout
        while not self._present:
            if clock() > deadline:
                raise DriverError("no /robotis/present_joint_states from the robot")
            sleep(0.01)
        self._q_cmd = {n: self._present[n] for n in self.model.arm_joints}
        bus.publish("/robotis/set_control_mode", "std_msgs/String", {"data": "DirectControlMode"})

    # -- bus callbacks ------------------------------------------------------------------------------
    def _on_joints(self, msg: dict) -> None:
        with self._lock:
            self._present.update(zip(msg["name"], (float(v) for v in msg["position"])))

    def _on_image(self, msg: dict) -> None:
        with self._lock:
            self._image = msg

    # -- sensing ------------------------------------------------------------------------------------
    def close(self) -> None:
        self.bus.close()

    def time(self) -> float:
        return self._clock() - self._t0

    def joint_positions(self) -> dict[str, float]:
        with self._lock:
            q = dict(self._present)
        for arm in ARMS:
            q[self.model.arms[arm].press_joint] = self._press[arm].depth
        return q

    def press_extension(self, arm: str) -> float:
        return self._press[arm].depth

    def tip_positions(self, pressing: bool = False) -> dict[str, np.ndarray]:
        """The press is made by the arm itself: FK of the encoders is already the pressing point;
        the rest point (`pressing=False`) is where the tip returns to, the descent above it."""
        q = self.joint_positions()
        tips = self.ik.tip_positions({n: q[n] for n in self.model.arm_joints})
        if not pressing:
            tips = {arm: tips[arm] + np.array([0, 0, self._press[arm].depth]) for arm in ARMS}
        return tips

    def camera_frame(self, size: tuple[int, int] | None = None) -> np.ndarray:
        with self._lock:
            msg = self._image
        if msg is None:
            raise DriverError("no image from /robotis/sensor/camera/image_raw yet")
        return fit_frame(decode_image(msg), size)

    def keystrokes(self) -> list[KeyEvent]:
        events = []
        for name, down, t in self.key_input.poll():
            key = self._names.get(name)
            if key is not None:
                events.append(KeyEvent(key.index, key.name, down, t))
        return events

    # -- acting -------------------------------------------------------------------------------------
    def _hw_set_joints(self, q: dict[str, float]) -> None:
        self._q_cmd.update(q)

    def _hw_press(self, arm: str, extension: float, force: float) -> None:
        # No force control on the stock arm: a zero force means "do not push" (stay at the rest point).
        self._press[arm].target = extension if force > 0 else 0.0

    def _descend(self) -> dict[str, float]:
        """Advance each press by one tick at the press speed; joint targets lowering those tips."""
        q = {}
        for arm in ARMS:
            pr = self._press[arm]
            step = self.model.press_speed * self.control_dt
            pr.depth = float(np.clip(pr.target, pr.depth - step, pr.depth + step))
        pressing = [a for a in ARMS if self._press[a].depth > 1e-6]
        if pressing:
            rest = self.ik.tip_positions(self._q_cmd)
            targets = {a: rest[a] - np.array([0, 0, self._press[a].depth]) for a in pressing}
            for a, t in targets.items():
                self.check_tip(a, t)
            sol = self.ik.solve_or_raise(targets, self._q_cmd, lock_torso=True)
            q = {j: sol.q[j] for a in pressing for j in self.model.arms[a].joints}
        return q

    def _hw_advance(self, dt: float) -> None:
        ticks = max(1, round(dt / self.control_dt))
        for _ in range(ticks):
            start = self._clock()
            q = {**self._q_cmd, **self._descend()}
            self.bus.publish("/robotis/set_joint_states", "sensor_msgs/JointState",
                             {"name": list(q), "position": [float(v) for v in q.values()]})
            rest = self.control_dt - (self._clock() - start)
            if rest > 0:
                self._sleep(rest)
