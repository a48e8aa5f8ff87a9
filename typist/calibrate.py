"""Calibration: measure the setup, find the keyboard, press 'A' with the left arm and 'L' with the
right, fit the key frame.

Uses only what the robot senses: head-camera frames, joint encoders (FK), the finger's contact sensing
and the keyboard's own keystroke report. In order:
1. the camera's mounting, from the hands' markers (camera_calibration; reused while valid);
2. the table's height, by touching it beside the keyboard (the robot was only told it roughly;
   a driver that cannot sense contact keeps the height it was set up with);
3. the keyboard's pose from one frame (perception.keyboard_detector, or the learned detector);
4. the reference presses by the policy, from start points over the estimated keys, corrected in
   closed loop first (closed_loop: the fingertip and its key in one image);
5. keystroke feedback: a press that registered the wrong key tells where the finger really was (the
   layout says where that key lies), so the arm moves by the difference and presses again; a press
   that registered nothing is aimed again from the other arm's key. At most `retries` per arm.

Success is the paper's (DESIGN.md): the first key the left arm registers is 'A', the first the right
arm registers is 'L', and nothing else registered. `success_after_retries` counts step 5's work too.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .camera_calibration import CameraCalibration, ensure_calibrated
from .closed_loop import correct_start
from .drivers.base import Driver, KeyEvent
from .keyboard import Key, Keyboard, reference_keys
from .keyframe import KeyFrame, KeyFrameError, from_reference_presses
from .kinematics import IKError
from .motion import HOVER_M, PressResult, go_home, move_tips_and_wait, other, press_once, touch
from .perception.keyboard_detector import DetectionError, KeyboardDetection, detect_keyboard
from .policies import ReferencePolicy, start_tips
from .robot_model import ARMS

DETECTORS = ("opencv", "learned", "hybrid")
TABLE_PROBE_HEIGHTS_M = (0.035, 0.015, -0.005)   # over the table as set up; each probe reaches a stroke lower
TABLE_AGREE_M = 0.004       # the two arms' touches of a level table agree this well (each arm's encoders' own zero offsets: within 2 mm in 40 randomised scenes)
MAX_RETRIES = 2             # keystroke-feedback presses per arm after its first reference press


@dataclass
class Calibration:
    success: bool                       # the paper's: the first presses alone
    presses: dict[str, PressResult]     # each arm's first press
    frame: KeyFrame | None              # None when the presses could not define one
    detection: KeyboardDetection
    events: list[KeyEvent] = field(default_factory=list)   # everything the keyboard reported
    sim_seconds: float = 0.0
    reason: str = ""
    success_after_retries: bool = False
    retries: list[PressResult] = field(default_factory=list)   # the presses keystroke feedback asked for
    camera: CameraCalibration | None = None     # None: the camera taken as mounted as drawn
    table_z: float | None = None        # the table's height as touched
    # arm -> key index -> that key's top (base frame) as the arm's presses here found it: the tip at
    # the keystroke plus the actuation depth, for a press that put that key alone down (see Typewriter)
    key_tops: dict[str, dict[int, float]] = field(default_factory=dict)

    @property
    def pressed(self) -> dict[str, str | None]:
        return {arm: (r.event.name if r.event else None) for arm, r in self.presses.items()}


def locate_keyboard(driver: Driver, keyboard: Keyboard, detector: str = "opencv") -> KeyboardDetection:
    """The keyboard's pose from one head-camera frame, through the robot's camera model and on its
    table: `opencv` fits the layout's case to what differs from the table (perception.keyboard_detector);
    `learned` uses the trained detector's box (perception.start_points.detection_from_box); `hybrid`
    finds the box with the learned detector and fits the case inside it."""
    k = driver.model.camera.intrinsics()
    if detector == "opencv":
        return detect_keyboard(driver.camera_frame(), keyboard, k, driver.camera_pose(), driver.table_z)
    if detector == "hybrid":
        from .perception.frames import box_in_full_frame, learning_frame
        box = learned_detector()(learning_frame(driver)).keyboard
        frame = driver.camera_frame()
        region = None if box is None else box_in_full_frame(box, frame.shape[:2])
        return detect_keyboard(frame, keyboard, k, driver.camera_pose(), driver.table_z, region)
    if detector != "learned":
        raise ValueError(f"unknown detector '{detector}'; choose from {', '.join(DETECTORS)}")
    from .perception.frames import intrinsics, learning_frame
    from .perception.start_points import detection_from_box
    box = learned_detector()(learning_frame(driver)).keyboard
    if box is None:
        raise DetectionError("the learned detector found no keyboard in view")
    return detection_from_box(box, keyboard, driver.camera_pose(), intrinsics(driver.model.camera),
                              driver.table_z)


def look_again(driver: Driver, keyboard: Keyboard, detector: str = "opencv") -> tuple[float, float, float]:
    """The keyboard's pose (x, y, yaw of its frame in the base frame), looked for anew from the home
    pose (the arms out of the camera's view): what typing uses when its presses say the keyboard moved."""
    go_home(driver)
    det = locate_keyboard(driver, keyboard, detector)
    return det.x, det.y, det.yaw


@functools.lru_cache(maxsize=1)
def learned_detector():
    from .perception.detector import Detector
    return Detector.load()


def measure_table(driver: Driver) -> float:
    """The table top's height by touch: each fingertip goes down beside the keyboard (where its arm rests
    at home) from above the height the robot was set up for, a stroke at a time, until it meets the table.
    Both arms touch: a wide keyboard's case can reach under one arm's home point (a layout 490 mm wide,
    its letters on the right, turned 13 deg: the left finger met the case 14 mm over the table, and the
    keyboard seen from that height was 10 mm off and its keys out of the presses' reach). The left arm's
    height stands unless the right one's is lower by more than TABLE_AGREE_M: nothing stands under the
    table's top, and on a level table the two agree."""
    homes = driver.ik.tip_positions(driver.ik.home().q)
    found: dict[str, float] = {}
    try:
        for height in TABLE_PROBE_HEIGHTS_M:
            todo = [arm for arm in ARMS if arm not in found]
            if not todo:
                break
            # Both fingers go down together, then touch one after the other.
            move_tips_and_wait(driver, {arm: np.array([*homes[arm][:2], driver.model.table_z + height]) for arm in todo})
            for arm in todo:
                tip = touch(driver, arm)
                if tip is not None:
                    found[arm] = float(tip[2])
    finally:
        go_home(driver)
    if not found:
        lowest = driver.model.table_z + TABLE_PROBE_HEIGHTS_M[-1] - driver.model.press_stroke
        raise DetectionError(f"the fingers found no table beside the keyboard down to {lowest:.3f} m "
                             "(its set-up height is far off)")
    left, lowest = found.get("left"), min(found.values())
    if left is not None and left - lowest <= TABLE_AGREE_M:
        return left
    if left is not None:
        driver.note(f"the left finger met something {(left - lowest) * 1000:.0f} mm over where the right one met "
                    "the table (the keyboard's case?); the table is the lower")
    return lowest


def _aim_from(keyboard: Keyboard, detection: KeyboardDetection, target: Key, pressed: Key, tip: np.ndarray) -> np.ndarray:
    """Where `target` lies, given that the fingertip at `tip` pressed the key `pressed`: the layout's
    offset between the two keys, turned by the keyboard's estimated yaw, from the press point."""
    ends = detection.to_base(np.array([target.center, pressed.center]), 0.0)
    return np.array([*(tip[:2] + ends[0, :2] - ends[1, :2]), tip[2]])


def feedback_presses(driver: Driver, keyboard: Keyboard, detection: KeyboardDetection,
                     first: dict[str, PressResult], retries: int) -> tuple[dict[str, PressResult], list[PressResult]]:
    """Keystroke feedback: press again, at most `retries` times per arm, where the registered keys say
    the reference key is. Returns each arm's last press and the retries made, in order."""
    expected = dict(zip(ARMS, reference_keys(keyboard)))
    last, made = dict(first), []
    act = keyboard.actuation_mm / 1000
    for _ in range(retries):
        todo = [arm for arm in ARMS if last[arm].event is None or last[arm].event.key_index != expected[arm].index]
        for arm in todo:
            source = last[arm] if last[arm].event is not None else last[other(arm)]
            if source.event is None:
                continue            # nothing registered anywhere yet: nothing to aim from
            goal = _aim_from(keyboard, detection, expected[arm], keyboard.keys[source.event.key_index], source.tip)
            try:
                move_tips_and_wait(driver, {arm: goal + np.array([0.0, 0.0, act + HOVER_M])})
            except IKError:
                continue
            last[arm] = press_once(driver, arm, act, expected=expected[arm].index)
            made.append(last[arm])
    return last, made


def _is_reference(result: PressResult, key: Key) -> bool:
    return result.event is not None and result.event.key_index == key.index


@dataclass
class Aim:
    """Where the reference presses start: the keyboard as seen, each arm's hover point over its key."""
    detection: KeyboardDetection
    tips: dict[str, np.ndarray]
    camera: CameraCalibration | None


def aim_reference_presses(driver: Driver, keyboard: Keyboard, detector: str, camera: bool = True,
                          closed_loop: bool = True, save_camera: bool = True, move=move_tips_and_wait) -> Aim:
    """Steps 1-4 up to the policy: the camera's mounting, the table's height, the keyboard's pose and
    the start points over 'A' and 'L' (corrected in closed loop); the arms end hovering there. The
    learning environment's `calibrated` start runs exactly this, so agents train from what they get
    (`move`: how the camera calibration's poses are reached; the environment jumps there)."""
    go_home(driver)
    driver.keystrokes()                     # forget anything before calibration
    cam_cal = ensure_calibrated(driver, save=save_camera, move=move)[0] if camera else None
    if driver.senses_contact and driver.floor_z is None:     # a dry run touches nothing
        driver.table_z = measure_table(driver)
    detection = locate_keyboard(driver, keyboard, detector)
    tips = start_tips(keyboard, detection)
    if closed_loop:
        tips = correct_start(driver, tips)
    return Aim(detection, tips, cam_cal)


def calibrate(driver: Driver, keyboard: Keyboard, policy: ReferencePolicy, detector: str | None = None,
              camera: bool = True, closed_loop: bool = True, retries: int = MAX_RETRIES,
              save_camera: bool = True) -> Calibration:
    """`detector` None: the policy's own (`policy.detector`). `camera`: use the camera's measured mounting
    (a valid calibration of this setup, or a new self-calibration, kept in the setup's file with
    `save_camera`); off, the camera is taken as mounted as drawn. `closed_loop`: correct the start
    points with the fingertip and its key in one image before the policy acts. `retries`: keystroke-
    feedback presses per arm after a wrong or empty first press (0: the paper's single attempt)."""
    start = driver.time()
    expected = dict(zip(ARMS, reference_keys(keyboard)))
    aim = aim_reference_presses(driver, keyboard, detector or policy.detector, camera, closed_loop, save_camera)
    detection, cam_cal = aim.detection, aim.camera
    pressed = policy.press_reference_keys(driver, keyboard, detection, aim.tips)
    presses = {arm: pressed.get(arm) or PressResult(arm, None, None, 0.0, []) for arm in ARMS}
    extra_downs = [ev for r in presses.values() for ev in r.other_events if ev.down]
    success = all(_is_reference(presses[arm], expected[arm]) for arm in ARMS) and not extra_downs
    final, made = feedback_presses(driver, keyboard, detection, presses, retries) if not success else (presses, [])
    # (The arms press together: the keyboard's report in the order it happened, as the computer saw it.)
    events = sorted((ev for r in list(presses.values()) + made for ev in r.events), key=lambda e: e.time)
    after = all(_is_reference(final[arm], expected[arm]) for arm in ARMS)
    frame, reason = None, ""
    hit = {arm: r for arm, r in final.items() if r.event is not None}
    if len(hit) == 2 and hit["left"].event.key_index != hit["right"].event.key_index:
        kl, kr = (keyboard.keys[hit[a].event.key_index] for a in ARMS)
        act = keyboard.actuation_mm / 1000
        top = float(np.mean([hit[a].tip[2] for a in hit])) + act   # key tops: the tips at actuation + travel
        try:
            frame = from_reference_presses(keyboard, kl, hit["left"].tip, kr, hit["right"].tip, top)
        except KeyFrameError:
            if after:       # 'A' and 'L' themselves lie at the wrong spacing: the layout is wrong
                raise
            reason = f"pressed {kl.name!r} and {kr.name!r}, whose spacing does not fit the layout either"
        else:
            for r in list(presses.values()) + made:     # a wrong key says where its finger was, too
                if r.event is not None and r is not final[r.arm]:
                    frame.add(keyboard.keys[r.event.key_index], r.tip)
    elif not hit:
        idle = [arm for arm in ARMS if arm not in pressed]
        early = list(dict.fromkeys(ev.name for r in list(presses.values()) + made for ev in r.other_events if ev.down))
        if idle:
            reason = f"the policy did not press with the {' and '.join(idle)} arm"
        elif early:     # (a keyboard higher than the table touched says so; so does a dry run's robot.yaml)
            reason = (f"keys registered before the fingers could have reached the key tops "
                      f"({', '.join(map(repr, early))}): the keyboard stands higher than the robot measured or was told "
                      "(a dry run takes setup.table_z_m as it stands)")
        else:
            reason = "no reference press registered a key"
    else:
        reason = "a reference press registered no key" if len(hit) < 2 else "both arms pressed the same key"
    if not success and not reason:
        first = {arm: presses[arm].event.name if presses[arm].event else None for arm in ARMS}
        reason = f"pressed {first['left']!r} and {first['right']!r} first"
        if all(_is_reference(presses[arm], expected[arm]) for arm in ARMS):
            reason += f", but {', '.join(repr(ev.name) for ev in extra_downs)} registered as well"
    return Calibration(success, presses, frame, detection, events, driver.time() - start, reason, after, made,
                       cam_cal, driver.table_z, felt_tops(list(presses.values()) + made, keyboard.actuation_mm / 1000))


def felt_tops(presses: list[PressResult], act: float) -> dict[str, dict[int, float]]:
    """Each arm's key tops as its presses found them (PressResult.key_top), a key's highest counting
    (the others' keystrokes were read later), from the presses that put one key down."""
    tops: dict[str, dict[int, float]] = {arm: {} for arm in ARMS}
    for r in presses:
        top = r.key_top(act)
        if top is not None and not any(e.down for e in r.other_events):
            tops[r.arm][r.event.key_index] = max(top, tops[r.arm].get(r.event.key_index, -np.inf))
    return tops
