"""Arm motions shared by calibration and typing: fingertips to hover points, and one physical press.

A press extends the finger's force-limited actuator until the keyboard reports a key down (or the
stroke runs out: nothing was there), notes where the fingertip was at that moment (forward kinematics
of the encoders, press extension included), and retracts. Which arm pressed is known because only one
finger presses at a time (the other may still be on its way up from its key: the caller names that
key `foreign`).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .drivers.base import Driver, DriverError, KeyEvent, SafetyError
from .kinematics import IKError
from .robot_model import ARMS

HOVER_M = 0.010          # fingertip height above the (estimated) key tops while moving
MIN_PRESS_EXTENSION_M = 0.5 * HOVER_M   # a finger extended less than this cannot have pressed a key
EXPECTED_MIN_M = 0.001   # ... but the key under it, which no other finger presses, from this far (press_once)
CLEAR_M = 0.004          # the finger counts as retracted once its tip is this far above the key tops
PRESS_TIMEOUT_S = 0.6
WAYPOINT_SPACING_M = 0.004   # IK waypoints along a straight fingertip path
JOINT_STEP_RAD = 0.03        # waypoints of a joint-space line are at most this far apart in any joint
LINE_SAG_M = 0.001           # a joint-space line's fingertip may pass this far below the straight one ...
LINE_OFF_M = 0.005           # ... and this far beside it (on the way; both ends are on it)
STALL_WINDOW_S = 0.03        # a press that extends less than STALL_TRAVEL_M in this long has stalled
STALL_TRAVEL_M = 1e-4
LOW_M = 0.05                 # a fingertip this near the table height is low (keyboards are 10-40 mm tall) ...
LIFT_M = 0.03                # ... and go_home lifts it this far straight up before its joint-space move


@dataclass
class PressResult:
    arm: str
    event: KeyEvent | None      # the first key-down while this finger pressed, None on a miss
    tip: np.ndarray | None      # base-frame fingertip position at that moment
    extension: float            # press actuator extension at actuation (m)
    other_events: list[KeyEvent]   # anything else the keyboard reported meanwhile
    stall_tip: np.ndarray | None = None   # where the tip stopped when the finger stalled on something
    clear_at: float = 0.0       # the extension at which the finger is clear of the key tops again

    def key_top(self, actuation_m: float) -> float | None:
        """Where this press says its key's top is (base frame): `actuation_m` above the fingertip at
        its keystroke. A keystroke read late puts it low (Driver.keystroke_overrun_m)."""
        return None if self.event is None or self.tip is None else float(self.tip[2]) + actuation_m

    @property
    def events(self) -> list[KeyEvent]:
        """Everything the keyboard reported during the press, in the order it happened. (Registering
        event first, a key-up reported before it came after its key-down: the space bar, pressed by
        the arms in turns, was taken to be up while down, and a Shift let go during the press would
        have read as held for its key.)"""
        return sorted(([self.event] if self.event else []) + self.other_events, key=lambda e: e.time)



def plan_tips(driver: Driver, targets: dict[str, np.ndarray], lock_torso: bool = False,
              start_tips: dict[str, np.ndarray] | None = None,
              spacing: float = WAYPOINT_SPACING_M) -> list[dict[str, float]]:
    """Joint waypoints moving the fingertips in straight lines (Cartesian, both arms in step) from
    where they are to `targets`. IK at every few millimetres from the previous solution keeps the
    motion on one solution branch, so the tips never sweep through the keys between two poses.
    Arms without a target hold their tips (at `start_tips`, if given, else where they are).
    In a dry run (`driver.floor_z` set) a target below the floor is lifted onto it: the same motions,
    never lower (the driver refuses a target below the floor; a rehearsal should not stop on one)."""
    q = driver.joint_positions()
    q_prev = {n: q[n] for n in driver.model.arm_joints}
    here = driver.ik.tip_positions(q_prev)
    here = {arm: (start_tips or {}).get(arm, here[arm]) for arm in ARMS}
    goal = {arm: np.asarray(targets.get(arm, here[arm]), float) for arm in ARMS}
    if driver.floor_z is not None:
        goal = {arm: np.array([*g[:2], max(g[2], driver.floor_z)]) for arm, g in goal.items()}
    dist = max(float(np.linalg.norm(goal[a] - here[a])) for a in ARMS)
    n = max(1, int(np.ceil(dist / spacing)))
    movers = set(driver.model.arm_joints) if not lock_torso else {
        j for arm in targets for j in driver.model.arms[arm].joints}
    path = []
    for i in range(1, n + 1):
        f = i / n
        step = {arm: here[arm] + f * (goal[arm] - here[arm]) for arm in ARMS}
        sol = driver.ik.solve_or_raise(step, q_prev, lock_torso=lock_torso)
        q_prev = sol.q
        path.append({j: sol.q[j] for j in movers})
    return path


def joint_line(driver: Driver, arm: str, goal_q: dict[str, float], goal_tip: np.ndarray,
               at_least: int = 1) -> list[dict[str, float]] | None:
    """Joint waypoints from where `arm` is to `goal_q` (its fingertip at `goal_tip`) along a straight
    line in joint space: the quickest path at the joints' own limits (its largest joint change, rest
    to rest). None where the fingertip on the way would pass more than LINE_SAG_M below the straight
    fingertip line between the ends (into the keys) or LINE_OFF_M beside it, checked at every
    waypoint and halfway between them. `at_least` waypoints (the straight line's own count keeps the
    arms' clearance checks as dense)."""
    q = driver.joint_positions()
    names = list(driver.model.arms[arm].joints)
    a = np.array([q[n] for n in names])
    b = np.array([goal_q[n] for n in names])
    n = max(at_least, int(np.ceil(np.max(np.abs(b - a)) / JOINT_STEP_RAD)), 1)
    start_tip = driver.ik.tip_positions(q)[arm]
    pose = dict(q)
    for f in np.linspace(0.0, 1.0, 2 * n + 1)[1:-1]:
        pose.update(zip(names, a + f * (b - a)))
        tip = driver.ik.tip_positions(pose)[arm]
        line = start_tip + f * (goal_tip - start_tip)
        if tip[2] < line[2] - LINE_SAG_M or np.linalg.norm(tip[:2] - line[:2]) > LINE_OFF_M:
            return None
    return [dict(zip(names, map(float, a + f * (b - a)))) for f in np.linspace(0.0, 1.0, n + 1)[1:]]


def move_tips(driver: Driver, targets: dict[str, np.ndarray], lock_torso: bool = False,
              start_tips: dict[str, np.ndarray] | None = None) -> float:
    """Start a straight-line fingertip motion to `targets`; returns its duration (s)."""
    return driver.move_path(plan_tips(driver, targets, lock_torso, start_tips))


def move_tips_and_wait(driver: Driver, targets: dict[str, np.ndarray], lock_torso: bool = False) -> None:
    move_tips(driver, targets, lock_torso)
    driver.wait_motion()


def press_timeout(driver: Driver) -> float:
    """How long a press, or a finger's way back up, may take (s): a slowed robot's stroke takes longer."""
    return PRESS_TIMEOUT_S / driver.speed_scale


def press_once(driver: Driver, arm: str, actuation_m: float, hold: bool = False,
               force_fraction: float = 1.0, each_tick=None, wait_clear: bool = True,
               foreign: frozenset[int] = frozenset(), min_extension: float = MIN_PRESS_EXTENSION_M,
               expected: int | None = None, in_air_m: float = 0.0) -> PressResult:
    """Press with `arm` until a key registers; release it unless `hold` (Shift is held this way).
    The press also ends when the stroke runs out or the finger stalls (it pushes on something that is
    not a key, or too weakly to move one): the actuator's own sensing, no keystroke.
    Returns once the finger is clear of the key tops again (`actuation_m`: the keys' actuation travel),
    or, without `wait_clear`, as soon as it is on its way up: the caller then waits for the result's
    `clear_at` before this arm moves or presses again (the other arm may press meanwhile).
    `each_tick()`, if given, runs after every control tick meanwhile (the other arm's motions).
    Key-downs of the `foreign` keys (the other finger's, still on its way up) are never this press's,
    nor any before the finger has extended `min_extension` (it could not have reached a key yet), except
    the `expected` key's (a reference key, which no other finger presses) from EXPECTED_MIN_M on: a
    keyboard standing higher than the robot believes (a dry run does not touch the table) registers
    its key early, and a press that ignored it pushed on to the end of its stroke. `in_air_m`: how far
    the finger goes before it could meet a key top (Driver.press)."""
    driver.press(arm, force_fraction, in_air_m)
    start = driver.time()
    event, tip, ext, others, stall_tip = None, None, 0.0, [], None
    stroke = driver.model.press_stroke
    history = deque()   # (time, extension), oldest first: a stalled finger stops extending
    timeout = press_timeout(driver)
    while driver.time() - start < timeout:
        driver.advance(driver.control_dt)
        if each_tick is not None:
            each_tick()
        for ev in driver.keystrokes():
            # A key-down before the finger could have reached the key tops is not this press's (a
            # keystroke the keyboard reported late, or another finger's).
            reached = min_extension if ev.key_index != expected else min(min_extension, EXPECTED_MIN_M)
            if ev.down and event is None and ev.key_index not in foreign and driver.press_extension(arm) >= reached:
                event = ev
                ext = driver.press_extension(arm)
                tip = driver.tip_positions(pressing=True)[arm]
            else:
                others.append(ev)
        now, extension = driver.time(), driver.press_extension(arm)
        history.append((now, extension))
        while len(history) > 1 and now - history[1][0] >= STALL_WINDOW_S:
            history.popleft()   # history[0]: the newest sample at least a window old, once there is one
        if event is not None or extension > stroke - 5e-4:
            break
        then, before = history[0]
        if now - then >= STALL_WINDOW_S and now - start > STALL_WINDOW_S * 2 and extension - before < STALL_TRAVEL_M:
            stall_tip = driver.tip_positions(pressing=True)[arm]
            break
    # At actuation the tip was `actuation_m` below the key tops; it is clear CLEAR_M above them.
    clear_at = max(ext - actuation_m - CLEAR_M, 0.0) if event is not None else 0.0
    if not hold:
        driver.release(arm)
        if wait_clear:
            others += wait_retracted(driver, arm, clear_at, each_tick)
    elif event is not None:
        driver.hold_press(arm)
    return PressResult(arm, event, tip, ext, others, stall_tip, clear_at)


def touch(driver: Driver, arm: str) -> np.ndarray | None:
    """Extend the arm's finger until it stalls on something (contact sensing: the force-limited actuator
    stops extending) and retract; returns where the fingertip stopped (base frame), or None when the
    stroke ran out with nothing touched (or a key registered: that was no surface)."""
    result = press_once(driver, arm, 0.0)
    if result.event is not None or result.stall_tip is None:
        return None
    return result.stall_tip


def wait_retracted(driver: Driver, arm: str, clear_at: float = 0.0, each_tick=None) -> list[KeyEvent]:
    """Wait until the finger's extension is below `clear_at`; returns the events seen meanwhile."""
    events = []
    start = driver.time()
    while driver.press_extension(arm) > clear_at + 1e-4:
        driver.advance(driver.control_dt)
        if each_tick is not None:
            each_tick()
        events += driver.keystrokes()
        if driver.time() - start > press_timeout(driver):
            raise DriverError(f"the {arm} finger did not retract")
    return events


def go_home(driver: Driver) -> None:
    """Both arms to the home pose (hands beside the keyboard, out of the camera's way). A fingertip
    within LOW_M of the table (over the keys, or on the table) first goes LIFT_M straight up: a move
    in joint space from just over the keys swept a finger through them (caps lock, 'a', 's' and 'd'
    typed on the way to looking for a bumped keyboard again)."""
    tips = driver.tip_positions()
    low = [arm for arm in ARMS if tips[arm][2] < driver.table_z + LOW_M]
    if low:
        try:
            move_tips_and_wait(driver, {arm: tips[arm] + np.array([0.0, 0.0, LIFT_M]) for arm in low})
        except (IKError, SafetyError):
            pass            # out of reach straight up (or of the safe workspace): home as before
    driver.move_joints(driver.ik.home().q)
    driver.wait_motion()


def other(arm: str) -> str:
    return ARMS[1 - ARMS.index(arm)]
