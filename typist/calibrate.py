"""Calibration: find the keyboard, press 'A' with the left arm and 'L' with the right, fit the key frame.

Uses only what the robot senses: one head-camera frame, joint encoders (FK) and the keyboard's own
keystroke report. Success is the paper's (DESIGN.md): the first key the left arm registers is 'A', the
first the right arm registers is 'L', and nothing else registered.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .drivers.base import Driver, KeyEvent
from .keyboard import Keyboard, reference_keys
from .keyframe import KeyFrame, KeyFrameError, from_reference_presses
from .motion import PressResult
from .perception.keyboard_detector import DetectionError, KeyboardDetection, detect_keyboard
from .policies import ReferencePolicy


@dataclass
class Calibration:
    success: bool
    presses: dict[str, PressResult]
    frame: KeyFrame | None              # None when the presses could not define one
    detection: KeyboardDetection
    events: list[KeyEvent] = field(default_factory=list)   # everything the keyboard reported
    sim_seconds: float = 0.0
    reason: str = ""

    @property
    def pressed(self) -> dict[str, str | None]:
        return {arm: (r.event.name if r.event else None) for arm, r in self.presses.items()}


def go_home(driver: Driver) -> None:
    """Both arms to the home pose (hands beside the keyboard, out of the camera's way)."""
    home = driver.ik.home().q
    driver.move_joints(home)
    driver.wait_motion()


DETECTORS = ("opencv", "learned", "hybrid")


def locate_keyboard(driver: Driver, keyboard: Keyboard, detector: str = "opencv") -> KeyboardDetection:
    """The keyboard's pose from one head-camera frame: `opencv` fits the layout's case to the dark
    outline (perception.keyboard_detector); `learned` uses the trained detector's box and the table
    height measured at setup (perception.start_points.detection_from_box); `hybrid` finds the box
    with the learned detector and fits the outline inside it."""
    if detector == "opencv":
        return detect_keyboard(driver.camera_frame(), keyboard, driver.model.camera.intrinsics(),
                               driver.camera_pose())
    if detector == "hybrid":
        from .perception.frames import box_in_full_frame, learning_frame
        box = learned_detector()(learning_frame(driver)).keyboard
        frame = driver.camera_frame()
        region = None if box is None else box_in_full_frame(box, frame.shape[:2])
        return detect_keyboard(frame, keyboard, driver.model.camera.intrinsics(), driver.camera_pose(), region)
    if detector != "learned":
        raise ValueError(f"unknown detector '{detector}'; choose from {', '.join(DETECTORS)}")
    from .perception.frames import intrinsics, learning_frame
    from .perception.start_points import detection_from_box
    box = learned_detector()(learning_frame(driver)).keyboard
    if box is None:
        raise DetectionError("the learned detector found no keyboard in view")
    return detection_from_box(box, keyboard, driver.camera_pose(), intrinsics(driver.model.camera),
                              driver.model.table_z)


@functools.lru_cache(maxsize=1)
def learned_detector():
    from .perception.detector import Detector
    return Detector.load()


def calibrate(driver: Driver, keyboard: Keyboard, policy: ReferencePolicy, detector: str | None = None) -> Calibration:
    """`detector` None: the policy's own (`policy.detector`: hybrid for the trained agents, opencv for scripted)."""
    start = driver.time()
    key_a, key_l = reference_keys(keyboard)
    go_home(driver)
    driver.keystrokes()                     # forget anything before calibration
    detection = locate_keyboard(driver, keyboard, detector or policy.detector)
    pressed = policy.press_reference_keys(driver, keyboard, detection)
    idle = [arm for arm in ("left", "right") if arm not in pressed]
    presses = {arm: pressed.get(arm) or PressResult(arm, None, None, 0.0, []) for arm in ("left", "right")}
    act = keyboard.actuation_mm / 1000
    events = [ev for r in presses.values() for ev in r.events]
    expected = {"left": key_a, "right": key_l}
    extra_downs = [ev for r in presses.values() for ev in r.other_events if ev.down]
    success = all(r.event is not None and r.event.key_index == expected[arm].index for arm, r in presses.items()) \
        and not extra_downs
    frame, reason = None, ""
    hit = {arm: r for arm, r in presses.items() if r.event is not None}
    if len(hit) == 2 and hit["left"].event.key_index != hit["right"].event.key_index:
        kl, kr = (keyboard.keys[hit[a].event.key_index] for a in ("left", "right"))
        # Key tops: where the tip was at actuation, plus the actuation travel.
        top = float(np.mean([hit[a].tip[2] for a in hit])) + act
        try:
            frame = from_reference_presses(keyboard, kl, hit["left"].tip, kr, hit["right"].tip, top)
        except KeyFrameError:
            if success:     # 'A' and 'L' themselves lie at the wrong spacing: the layout is wrong
                raise
            reason = (f"pressed {kl.name!r} and {kr.name!r}, whose spacing does not fit the layout either")
    elif idle:
        reason = f"the policy did not press with the {' and '.join(idle)} arm"
    else:
        reason = "a reference press registered no key" if len(hit) < 2 else "both arms pressed the same key"
    if not success and not reason:
        reason = f"pressed {presses['left'].event.name!r} and {presses['right'].event.name!r}"
    return Calibration(success, presses, frame, detection, events, driver.time() - start, reason)
