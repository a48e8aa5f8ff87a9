"""Typing text with both arms, checked keystroke by keystroke against what the computer received.

The keyboard is split between the arms at its middle (halfway between the reference keys 'A' and 'L');
a character that needs Shift gets it from the other arm, which holds the Shift key on its own side
(a capital whose only Shift is on its own side is typed with Caps Lock, and Caps Lock is kept as each
letter wants it, whoever put it on);
the space bar goes to whichever arm its neighbours in the text leave free, and where two keys in a row
by the split are too close for both hands at once ('t' then 'h'), one arm presses both. The arms move each on their
own with the torso held: while one presses, the other is already on its way to the next key it will
press, as soon as its path keeps clear of the pressing arm's: the robot's collision shapes of the two
arms (forearm, hand, fingertip; `ArmClearance`) stay CLEARANCE_M apart at every pair of waypoints of
the two paths that the arms may pass within TIME_SLACK_S of each other (the paths are timed: an arm may
set off towards where the other is leaving), and an idle arm that may not go to its next key yet waits
as near to it as keeps that clearance. Where the separate paths would cross, or a key is out of reach with the
torso held, both arms move together with the torso. A press sets off in its arm's last millimetres over
the key, so that the finger reaches the key tops as the arm comes to rest. A finger on its way up from
its key (or from a Shift let go) does not hold up the other arm's press, only its own arm's next
motion. After every press the typed text (`Editor`) is compared with
the goal: a wrong character is erased with Backspace and retyped, and every registered key, right or
wrong, refines the key frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .arm_clearance import ArmClearance
from .drivers.base import Driver, DriverError, JointPath, KeyEvent, rest_to_rest
from .editor import Editor
from .keyboard import Key, Keyboard, beyond_reach, reach_problem, reference_keys
from .keyframe import KeyFrame
from .kinematics import IKError
from .motion import (CLEAR_M, MIN_PRESS_EXTENSION_M, WAYPOINT_SPACING_M, joint_line, move_tips, other, plan_tips,
                     press_once, press_timeout, wait_retracted)
from .perception.keyboard_detector import DetectionError
from .robot_model import ARMS

CLEARANCE_M = 0.010        # the arms' collision shapes stay this far apart in every planned pose (arm_clearance)
ACROSS_MIN_MM = 50.0       # a key pressed across the split while the other arm holds a Shift this near it
                           # would bring the hands within the driver's 40 mm (a Planck's 'X' next but one)
ACROSS_REACH_PITCHES = 3.5 # ... and one no further than this from the split (an arm's reach across the middle)
CAPS_LIGHT_WAIT_S = 0.3    # after a press of Caps Lock, the keyboard's light follows it within this (where it tells)
CAPS_RUN_SHIFTS = 4        # capitals in a row that take this many Shift presses or more are typed with Caps Lock
MIN_HAND_GAP_MM = 90.0     # an idle arm waits this far along the rows from the pressing one, or nearer where clear
FAR_MM = 150.0             # fingertips this far apart along the rows are clear of each other without a check
PARK_STEP_MM = 5.0         # an idle arm's waiting point is looked for outwards in steps of this
HAND_OVER_PITCHES = 2.0    # two keys in a row this near (in key pitches) may go to one arm (_hand_over)
WINDING = 2.0              # a path timed at more than this times its largest joint's shortest move winds
PLAUSIBLE_MARGIN_MM = 15.0 # a registered key this far beyond the fingertip was not pressed by it
BORDER_MARGIN_MM = 4.0     # a second key down in one press counts if the tip was this close to it
MAX_TRIES_PER_CHAR = 4
# The note where typing presses off a Caps Lock the text did not put on.
STRAY_CAPS_LOCK = "Caps Lock was on (a press not meant for it); it was pressed off"
# ... and where the keyboard's light said it was on before typing began (Driver.caps_lock_on).
CAPS_LOCK_FOUND_ON = "Caps Lock was on at the start (the keyboard's light); it was pressed off"
DEAD_AFTER = 2             # presses on a key that register nothing at all before it counts as dead
KEY_BOTTOM_TOL_M = 0.002   # a finger that stopped this close to a pressed key's bottom pressed a key
MAX_LOOKS = 3              # times one text may look for a moved keyboard with the camera
RECENT_PRESSES, WRONG_TO_LOOK = 10, 3   # this many wrong presses among the latest: look again
NUDGE_MM = 4.0             # a press that put a neighbour down aims this much further from it next time
TYPING_HOVER_M = 0.006     # fingertip over the key tops between keys (a press starts here; the
                           # arm sets off once its finger is CLEAR_M up, motion.press_once)
LANDING_M = 0.001           # a press that sets off while its arm still moves (_move_overlapped) has its
                           # fingertip this far above the key tops when the arm comes to rest
EARLY_PRESS_RADIUS_M = 0.003   # ... and its fingertip (by the encoders) is this near its key's aim point
ROW_RISE_M = 0.0015        # a row's key tops stand at most this much higher than a neighbouring row's (keycaps
                           # sculpted row by row), or as much as the felt rows rise (a keyboard's tilt): where a
                           # finger waits in a row its arm has not pressed yet (_top_span); LANDING_M and the
                           # actuation depth are margin beyond
STEEPEST_TILT_DEG = 15.0   # the steepest a keyboard stands up on its feet (its feet give 5-12; --tilt goes to 15)
REACH_MARGIN_M = 0.0015    # a press's keystroke counts from this far above where its key's top should be
TIME_SLACK_S = 0.06         # two arms' waypoints this far apart in time may meet (_keeps_clear): late control
                           # ticks, servo noise; plus how far behind its commands either arm has lately been
LAG_FORGET = 0.1           # ... that lag forgotten at this many seconds per second (_behind)
STUCK_S = 0.5              # a key the robot is not holding that stays down this long is stuck
WAIT_FOR_WAY_S = 3.0       # an arm that has waited this long to set off moves with the other (_move_together)


def _spans(early: np.ndarray, late: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """From when until when an arm is near each waypoint of a path, given when it may pass each one
    at the earliest and the latest: from passing the one before until passing the one after, and
    at the last one for good."""
    before = np.concatenate([[-np.inf if early[0] == -np.inf else min(0.0, early[0])], early[:-1]])
    after = np.concatenate([late[1:], [np.inf]])
    return before, after


@dataclass
class _Rising:
    """A finger on its way up from a press that registered `key` (None: a lowered finger raised
    unpressed, see Typewriter._lower_waiting), while the other arm goes on: it is clear of the key
    tops at extension `clear_at`; `events` are its key's events seen meanwhile."""
    key: Key | None
    clear_at: float
    events: list[KeyEvent]


class _PathsCross(Exception):
    """Neither arm's separate path keeps clear of the other's (see _keeps_clear): move them together."""


class TypingError(ValueError):
    """The text cannot be typed on this keyboard (found before anything moves)."""


class TypingAborted(RuntimeError):
    """Typing stopped early; `typed` holds what the computer received until then."""

    def __init__(self, message: str, typed: str):
        super().__init__(message)
        self.typed = typed

    def __reduce__(self):
        # Rebuilt with both arguments: a run in a worker process (benchmarks, --jobs) hands it back whole.
        return type(self), (str(self), self.typed)


@dataclass(frozen=True)
class Stroke:
    char: str
    key: Key
    arm: str
    shift: Key | None          # the Shift key the other arm holds, if the character needs one
    caps: bool = False         # a letter typed with Caps Lock on: a capital with no Shift on the other side


@dataclass
class TypingReport:
    text: str
    typed: str
    keystrokes: int
    wrong_keystrokes: int
    corrections: int
    sim_seconds: float
    events: list[KeyEvent] = field(default_factory=list)
    start_at: int = 0          # characters of the text already there when this run began (--continue)

    @property
    def exact(self) -> bool:
        return self.typed == self.text

    @property
    def wpm(self) -> float:
        return ((len(self.text) - self.start_at) / 5) / (self.sim_seconds / 60) if self.sim_seconds > 0 else 0.0


def split_x(keyboard: Keyboard) -> float:
    """Keyboard-frame x (mm) where the left arm's half ends: the middle of the home row, i.e. half a
    key right of halfway between 'A' and 'L' (between 'G' and 'H' on a QWERTY keyboard)."""
    a, l = reference_keys(keyboard)
    return (a.center[0] + l.center[0]) / 2 + keyboard.pitch[0] / 2


def arm_for(keyboard: Keyboard, key: Key) -> str:
    # A key centred on the split (B on a staggered layout) goes to the left arm, as in touch typing.
    return "left" if key.center[0] <= split_x(keyboard) + 1e-3 else "right"


def outwards(arm: str) -> float:
    """The direction along the rows (keyboard x) towards `arm`'s own end of the keyboard."""
    return -1.0 if arm == "left" else 1.0


def require_backspace(keyboard: Keyboard) -> None:
    """Typing corrects a wrong keystroke with Backspace: a layout without one is refused (TypingError)."""
    if not keyboard.named("backspace"):
        raise TypingError(f"the keyboard '{keyboard.name}' has no Backspace key, which typing needs to correct "
                          "a wrong keystroke (label one in the layout)")


def plan_strokes(keyboard: Keyboard, text: str, avoid: frozenset[int] = frozenset()) -> list[Stroke]:
    """Key, arm and Shift for every character; raises TypingError before anything moves. Keys in
    `avoid` (found dead while typing) are replaced by another way to type the character where the
    layout has one (the numpad's digits, the other Shift)."""
    missing = keyboard.unsupported_chars(text)
    if missing:
        shown = ", ".join(repr(c) for c in missing)
        raise TypingError(f"the keyboard '{keyboard.name}' cannot type {shown}")
    require_backspace(keyboard)
    far = beyond_reach(keyboard)          # left out as dead keys are: a character has another key, or fails
    avoid = avoid | far
    shifts = sorted((k for k in keyboard.named("shift") if k.index not in avoid), key=lambda k: k.center[0])
    caps_lock = any(k.index not in avoid for k in keyboard.named("caps lock"))
    cache: dict[str, Stroke] = {}

    def outer_shift(side: str) -> Key | None:      # the Shift furthest out on that arm's side
        keys = [s for s in shifts if arm_for(keyboard, s) == side]
        return (keys[0] if side == "left" else keys[-1]) if keys else None

    for ch in dict.fromkeys(text):
        ways, across = [], []
        for key, needs_shift in keyboard.keys_for_char(ch):
            if key.index in avoid:
                continue
            arm = arm_for(keyboard, key)
            shift = None
            if needs_shift:
                shift = outer_shift(other(arm))
                if shift is None:
                    # One finger an arm: a letter whose only Shift is on its own side is typed with Caps
                    # Lock; failing that (a symbol, a layout without Caps Lock), the other arm presses
                    # the key across the split while this arm holds that Shift, where the two hands
                    # keep apart and the key is not far past the middle.
                    if key.is_letter and caps_lock:
                        ways.append(Stroke(ch, key, arm, None, caps=True))
                    shift = outer_shift(arm)
                    if shift is not None and np.linalg.norm(np.subtract(key.center, shift.center)) >= ACROSS_MIN_MM and \
                            abs(key.center[0] - split_x(keyboard)) <= ACROSS_REACH_PITCHES * keyboard.pitch[0]:
                        across.append(Stroke(ch, key, other(arm), shift))
                    continue
            ways.append(Stroke(ch, key, arm, shift))
        ways = ways or across
        if not ways:
            keys = [k for k, _ in keyboard.keys_for_char(ch)]
            if keys and all(k.index in far for k in keys):
                raise TypingError(f"{ch!r} is beyond the arms' reach on '{keyboard.name}': {reach_problem(keyboard, keys[0])}")
            dead = [k.name for k in keys if k.index in avoid and k.index not in far]
            why = f" (the '{dead[0]}' key does not register)" if dead else ""
            raise TypingError(f"{ch!r} needs a Shift key on the other arm's side of '{keyboard.name}'{why}"
                              if not dead else f"no working key types {ch!r} on '{keyboard.name}'{why}")
        cache[ch] = next((w for w in ways if not w.caps), ways[0])
    strokes = [cache[ch] for ch in text]
    if caps_lock:
        strokes = _caps_lock_for_runs(keyboard, strokes)
    # A key with a key's width on each side of the split (the space bar) is pressed by either arm:
    # by the one that neither pressed the character before nor presses the next, where there is one,
    # so that the arms take turns and each has a press's time to move.
    for i, s in enumerate(strokes):
        if s.shift is None and spans_split(keyboard, s.key):
            busy = [strokes[j].arm for j in (i - 1, i + 1) if 0 <= j < len(strokes)]
            free = [a for a in ARMS if a not in busy] or [a for a in ARMS if i == 0 or a != strokes[i - 1].arm]
            strokes[i] = replace(s, arm=free[0])
    return strokes


def _caps_lock_for_runs(keyboard: Keyboard, strokes: list[Stroke]) -> list[Stroke]:
    """Capitals in a row ('HELLO WORLD'; anything but a small letter may lie between them) that would
    take at least CAPS_RUN_SHIFTS presses of a Shift are typed with Caps Lock on instead. A Shift is
    held by the other arm and pressed anew wherever the letters change sides or something else comes
    between them; Caps Lock costs two presses (on, then off) wherever the run is. Measured on keyboards
    A, C, E and laptop-a (stop 46): 'NASA', two Shifts, 0.28 s slower with Caps Lock; 'HELLO WORLD
    THIS IS LOUD', fifteen, 3.0 s faster (about 0.26 s a Shift against 0.8 s for Caps Lock's two).
    The typewriter puts Caps Lock on and off as each letter wants (`Stroke.caps`); a symbol's Shift
    stays as it was."""
    out, run = list(strokes), []

    def close() -> None:
        shifts = sum(1 for i in run if strokes[i].shift is not None and
                     (i == 0 or strokes[i - 1].shift is None or strokes[i - 1].shift.index != strokes[i].shift.index))
        if shifts >= CAPS_RUN_SHIFTS:
            for i in run:
                if strokes[i].shift is not None:
                    out[i] = Stroke(strokes[i].char, strokes[i].key, arm_for(keyboard, strokes[i].key), None, caps=True)
        run.clear()

    for i, s in enumerate(strokes):
        if s.char.isalpha() and s.key.is_letter:
            if s.char.isupper():
                run.append(i)
            else:
                close()
    close()
    return out


def spans_split(keyboard: Keyboard, key: Key) -> bool:
    """Whether either arm can press `key` on its own side of the split (a key's width each side)."""
    half = key.size[0] / 2 - keyboard.pitch[0]
    return abs(key.angle_deg) < 1e-9 and key.center[0] - half <= split_x(keyboard) <= key.center[0] + half


class Typewriter:
    """Types text through a driver, given a calibrated key frame."""

    def __init__(self, driver: Driver, keyboard: Keyboard, frame: KeyFrame, editor: Editor | None = None,
                 keep: int = 0, look_again=None, tops: dict[str, dict[int, float]] | None = None):
        """`keep`: how many characters of the editor's text were there before calibration typed its
        'a' and 'l' (a text being continued); calibration's keystrokes are erased back to there.
        `look_again()`, if given, finds the keyboard with the camera once more (the arms out of its
        view) and returns its pose (x, y, yaw): used when the presses say the keyboard has moved. `tops`: the
        key tops each arm's presses found before typing (calibration's, `Calibration.key_tops`): the
        first keys typed in those rows have their fingers waiting low (_lower_waiting) too."""
        self.look_again = look_again
        self._moved = False
        self.looks = 0
        self.driver, self.keyboard, self.frame = driver, keyboard, frame
        self.editor = editor or Editor(keyboard)
        self.keep = keep
        self.avoid: set[int] = set()            # keys found dead
        self._silent: dict[int, int] = {}       # key index -> presses in a row that registered nothing
        self._down_since: dict[int, float] = {}  # keys down now (by the keyboard's report), since when
        self._right = 0                          # the typed text is right up to here (see _right_now)
        self.nudge: dict[int, np.ndarray] = {}   # key index -> aim offset (keyboard mm), see _aim_away
        self._recent_wrong: list[bool] = []      # whether each of the latest presses put a wrong key down
        self.holding: dict[str, Key | None] = {"left": None, "right": None}
        self._held_clear_at: dict[str, float] = {}   # arm -> the extension its held key's finger is clear at
        self.tips: dict[str, np.ndarray] = {}      # where each arm's tip is meant to be (hover)
        self._pending: list[tuple[str, np.ndarray]] = []   # (arm, goal) waiting for its way to be clear
        self._rising: dict[str, _Rising] = {}    # arm -> its finger's last press, on its way up
        self._lowered: dict[str, tuple[Key, np.ndarray]] = {}   # arm -> the key and hover point its finger waits low over (_lower_waiting)
        self._upcoming: tuple[str, Key, np.ndarray] | None = None   # the idle arm's next key, its hover point
        # arm -> key index -> its top's height (base frame), the highest that arm's presses of it found it
        # (each reading is low by as far as the finger went on before its keystroke was read: _seen_late).
        # Per arm: each arm's encoders carry their own zero offsets, so one arm's heights are not the other's.
        self._tops: dict[str, dict[int, float]] = {a: dict((tops or {}).get(a, {})) for a in ARMS}
        # arm -> key index -> the most its top may stand: a press of it from that arm ran its whole stroke
        # out and registered nothing, where the key might still lie deeper (_heard)
        self._under: dict[str, dict[int, float]] = {a: {} for a in ARMS}
        self._joints = {a: set(driver.model.arms[a].joints) for a in ARMS}
        q = driver.joint_positions()       # each key's pose is solved from here (_plan)
        self._home_pose = {n: q[n] for n in driver.model.arm_joints}
        self.clearance = ArmClearance(driver.model)
        self._plans: dict[tuple, list[dict[str, float]]] = {}   # see _plan
        self._paths: dict[str, list[dict[str, float]]] = {}     # arm -> the path it was last sent on
        self._distances: dict[tuple, np.ndarray] = {}           # see _keeps_clear
        self._times: dict[int, np.ndarray] = {}                 # id of a plan -> its waypoints' times (_timing)
        self._sent: dict[str, tuple[np.ndarray, float]] = {}    # arm -> its path's times, when it set off
        self._lag: dict[str, tuple[float, float]] = {}          # arm -> how far behind its path it was (s), when
        self._judged: dict[tuple, bool] = {}                     # see plan
        self.wrong = 0
        self.corrections = 0
        self._caps_tries = 0                      # presses to leave Caps Lock off at the end (_caps_to_turn_off)
        self._caps_ours = False                   # whether Caps Lock is on because the text's capitals asked for it
        self._caps_found_on = self.editor.caps_lock_at_start and self.editor.caps_lock   # on before the run, not pressed since
        self.events: list[KeyEvent] = []
        self._held_past: set[KeyEvent] = set()   # key-downs a finger holding Shift put down beside it (_take)
        self.act = keyboard.actuation_mm / 1000
        # How far a pressing finger may go on before its keystroke is read: a key's top may stand this much
        # higher than a press of it says (the simulator's tick, 1 mm; the robot's tick and USB polling, 0.8 mm).
        self._seen_late = driver.keystroke_overrun_m
        backspace = keyboard.find("backspace")
        self.backspace = Stroke("\b", backspace, arm_for(keyboard, backspace), None)
        caps = keyboard.named("caps lock")
        self.caps_lock = Stroke("", caps[0], arm_for(keyboard, caps[0]), None) if caps else None

    # -- geometry -------------------------------------------------------------------------------
    def aim(self, key: Key, arm: str | None = None) -> np.ndarray:
        """Where on `key` the arm presses (keyboard mm; by default the key's own arm): the centre, but
        on a wide key (the space bar, Shift, Enter) towards the arm's own end, three quarters of a key
        pitch in from it, so that the hands keep apart where the text alternates over the middle;
        plus any nudge away from a neighbour it was seen to put down."""
        extra = max(0.0, (key.size[0] - 1.5 * self.keyboard.pitch[0]) / 2)
        a = np.radians(key.angle_deg)
        along = outwards(arm or arm_for(self.keyboard, key)) * extra * np.array([np.cos(a), np.sin(a)])
        return np.asarray(key.center, float) + along + self.nudge.get(key.index, np.zeros(2))

    def hover(self, key: Key, arm: str | None = None) -> np.ndarray:
        arm = arm or arm_for(self.keyboard, key)
        return self._above(key, arm, self._hover_z(key, arm))

    def _above(self, key: Key, arm: str, z: float) -> np.ndarray:
        """The point at height `z` (base frame) over where `arm` presses `key`."""
        return np.array([*self.frame.to_base(self.aim(key, arm))[0], z])

    def _hover_z(self, key: Key, arm: str) -> float:
        """How high `arm`'s fingertip waits over `key` (and moves there): TYPING_HOVER_M over its row's top
        as that arm's presses found it. In a row it has not pressed yet, CLEAR_M (where a rising finger
        counts as clear of the key tops) over the most its felt rows let that row stand (_top_of), or
        TYPING_HOVER_M over the key frame's height, whichever is higher. A keyboard up on its feet puts
        its back rows higher than the home row the key frame's height is (10 degrees: the number row
        6.7 mm higher, in the way of a fingertip 6 mm over the home row) and its front rows lower (the
        press has further to go). Until some arm has felt a rise, the most a row behind may stand is the
        steepest keyboard's, not a guess: LANDING_M over it is enough (the first Backspace, 11.2 mm over
        the home row: 2.2 mm higher than with a guessed 1.5 mm a row and 6 mm over, which put the finger
        inside it at 15 degrees)."""
        top, felt = self._top_and_felt(key, arm)
        if felt:
            return top + TYPING_HOVER_M
        if top is None:
            return self.frame.top_z + TYPING_HOVER_M
        return max(self.frame.top_z + TYPING_HOVER_M, top + (CLEAR_M if self._rises()[2] else LANDING_M))

    def _over(self, key: Key, arm: str) -> np.ndarray:
        """Where `arm` goes to press `key`: its hover point, or where the arm is if that is right over the
        point and at most a hover higher or a millimetre lower: the same key again, its row's height
        found by the press before (a Backspace after a Backspace; the hover came down 3 mm), is pressed
        from there, the finger's 3 mm quicker than an arm's move down."""
        goal, at = self.hover(key, arm), self.tips.get(arm)
        if at is not None and np.linalg.norm(at[:2] - goal[:2]) < 5e-4 and -1e-3 <= at[2] - goal[2] <= TYPING_HOVER_M:
            return at.copy()
        return goal

    def _planned_at(self, key: Key, arm: str) -> np.ndarray:
        """Where the plan's judgements (which arm, kept for the whole text: _judged) take `arm` over `key`:
        its hover point at the key frame's height, so that they do not turn on how high the rows each
        arm has pressed so far stand (a millimetre either way)."""
        return self._above(key, arm, self.frame.top_z + TYPING_HOVER_M)

    def _aim_away(self, key: Key, downs: list[KeyEvent]) -> None:
        """A press meant for `key` that put another key down (too) was aimed too near that one: later
        presses of `key` aim a little further from it (the key frame, fitted to footprints, is only as
        good as half a key wherever presses have only ever landed inside their keys)."""
        wrong = any(d.key_index != key.index for d in downs)
        self._recent_wrong = (self._recent_wrong + [wrong])[-RECENT_PRESSES:]
        if sum(self._recent_wrong) >= WRONG_TO_LOOK:        # the frame is off, more than a key or two:
            self._moved, self._recent_wrong = True, []      # look for the keyboard again
        for d in downs:
            if d.key_index == key.index:
                continue
            away = np.subtract(key.center, self.keyboard.keys[d.key_index].center)
            if np.linalg.norm(away) < 1e-6:
                continue
            nudge = self.nudge.get(key.index, np.zeros(2)) + NUDGE_MM * away / np.linalg.norm(away)
            limit = min(key.size) / 2
            self.nudge[key.index] = nudge * min(1.0, limit / max(np.linalg.norm(nudge), 1e-9))

    def _clear_of(self, arm: str, target: np.ndarray, pressing: np.ndarray, exact: bool = True) -> np.ndarray:
        """`target` for the idle arm or, where its shapes would come within CLEARANCE_M of the
        pressing arm's at `pressing` (both at rest, the torso held), the nearest point outwards along
        the rows that keeps clear; never further out than MIN_HAND_GAP_MM from the pressing arm (the
        point it takes without `exact`: a motion the clearance is not checked for)."""
        kx_t = self.frame.to_keyboard(target)[0]
        kx_p = self.frame.to_keyboard(pressing)[0]
        sign = outwards(arm)
        gap = sign * (kx_t[0] - kx_p[0])
        if gap >= MIN_HAND_GAP_MM:
            return target
        at = lambda g: np.array([*self.frame.to_base(np.array([kx_p[0] + sign * g, kx_t[1]]))[0], target[2]])
        if not exact:
            return at(MIN_HAND_GAP_MM)
        them = self._rest_pose({other(arm): pressing})
        for g in np.arange(max(gap, 0.0), MIN_HAND_GAP_MM, PARK_STEP_MM) if them is not None else ():
            point = at(g) if g > gap else target
            try:
                if self.clearance.distance(self.driver.ik.solve_or_raise({arm: point}, them, True).q) >= CLEARANCE_M:
                    return point
            except IKError:
                continue
        return at(MIN_HAND_GAP_MM)

    def _pressed_by(self, result) -> list[KeyEvent]:
        """The keys this finger's press put down: the first one, and any other that went down during
        the press (a finger landing between two keys presses both), but not a bounce of a key held
        by the other arm."""
        held = {k.index for k in self.holding.values() if k is not None} | self._foreign(result.arm)
        downs = [result.event] if result.event else []
        return downs + [e for e in result.other_events if e.down and e.key_index not in held
                        and e not in self._held_past and all(e.key_index != d.key_index for d in downs)]

    def _foreign(self, arm: str) -> set[int]:
        """The key the other finger is rising from, or waits low over: its events are not `arm`'s press's."""
        o = other(arm)
        r = self._rising.get(o)
        keys = {r.key.index} if r is not None and r.key is not None else set()
        if o in self._lowered:
            keys.add(self._lowered[o][0].index)
        return keys

    def note(self, what: str) -> None:
        self.driver.note(what)

    def _learn(self, downs: list[KeyEvent], tip: np.ndarray | None) -> None:
        """Refine the key frame with the keys a press registered, each if that fingertip could have
        pressed it: a key the frame puts far from the fingertip went down for another reason and says
        nothing about where this finger is. Two keys from one press put the tip on their border."""
        if tip is None:
            return
        for i, event in enumerate(downs):
            key = self.keyboard.keys[event.key_index]
            # The first key the press put down may be far from where the frame thinks (it may have moved);
            # a second one went down with it only if the tip was on their border.
            reach = max(key.size) / 2 + (PLAUSIBLE_MARGIN_MM if i == 0 else BORDER_MARGIN_MM)
            if np.linalg.norm(self.frame.to_base(key.center)[0] - tip[:2]) * 1000 <= reach:
                moved = len(self.frame.relocations)
                self.frame.add(key, tip)
                if len(self.frame.relocations) > moved:
                    r = self.frame.relocations[-1]
                    self.note(f"the keyboard moved: a press on '{key.name}' landed {r['outside_mm']} mm outside it; "
                              f"re-located the keyboard from the keys hit ({r['moved_mm']} mm)")
                    self._moved = True

    # -- events ---------------------------------------------------------------------------------
    def _take(self, events: list[KeyEvent]) -> None:
        self.events += events
        self.editor.feed(events)
        for r in self._rising.values():
            r.events += [e for e in events if r.key is not None and e.key_index == r.key.index]
        for ev in events:
            if ev.down:
                self._down_since.setdefault(ev.key_index, ev.time)
            else:
                self._down_since.pop(ev.key_index, None)
            if ev.down:
                self._caught_early(ev)
                self._pushed_by_holder(ev)

    def _pushed_by_holder(self, ev: KeyEvent) -> None:
        """A finger holding Shift sinks on after its keystroke (the simulated one rests on the key with its
        force, a real one is held a little deeper): where it landed on Shift's edge it can put the key
        beside it down too, after its own press has returned. That key-down is the holding finger's:
        Shift aims away from it next time, and no other press is blamed (keyboard with Caps Lock right
        over Shift's edge, after a bump: Shift and Caps Lock together, 'j' for 'J', four times over, and
        typing gave up; the other arm's press on 'J' was nudged away from Caps Lock instead)."""
        if not any(self.holding.values()):
            return          # (the common case: no forward kinematics for every keystroke)
        key = self.keyboard.keys[ev.key_index]
        tips = self.driver.tip_positions(pressing=True)
        mm = {arm: np.linalg.norm(self.frame.to_base(key.center)[0] - tips[arm][:2]) * 1000 for arm in ARMS}
        arm = min(mm, key=mm.get)           # the finger nearest the key, if it holds Shift beside it
        held = self.holding[arm]
        if held is not None and held.index != key.index and mm[arm] <= max(key.size) / 2 + PLAUSIBLE_MARGIN_MM:
            self._held_past.add(ev)
            self._aim_away(held, [ev])
            self.wrong += 1

    def _caught_early(self, ev: KeyEvent) -> None:
        """A finger waiting low over its key (_lower_waiting) put that key down before its turn: its
        arm's height for the key was too low. It goes up at once, and that arm's top for the key is
        taken from where it registered, so that it waits higher from now on (the editor erases the
        early character, as any wrong one)."""
        for arm, (key, _) in list(self._lowered.items()):
            if ev.key_index == key.index:
                tip = self.driver.tip_positions(pressing=True)[arm]
                self._tops[arm][key.index] = max(float(tip[2]) + self.act, self._tops[arm].get(key.index, -np.inf))
                self.note(f"the {arm} finger waiting over '{key.name}' put it down before its turn; it waits higher")
                self._raise(arm)
                return

    def _heard(self, key: Key, result) -> None:
        """What a press of `key` says about the keyboard itself: a press that registered nothing at all
        (a lost keystroke, or a dead switch when it happens again), or one key registered twice."""
        if result.event is None and not any(e.down for e in result.other_events):
            span = self._top_span(key, result.arm) or (self.frame.top_z,) * 2
            stop = None if result.stall_tip is None else float(result.stall_tip[2])
            if stop is None:
                # The whole stroke and no keystroke: the key's top stands lower than actuation above where
                # the finger got to. Where the rows felt so far let it stand lower still (a row far behind
                # the home row, before any rise is felt, may stand anywhere in more than a stroke), that
                # is no missing key: the next press starts lower.
                deepest = float(self.driver.tip_positions()[result.arm][2]) - self.driver.model.press_stroke + 5e-4
                under = deepest + self.act
                if under > span[0] + 1e-4:
                    self._under[result.arm][key.index] = under
                    self.note(f"a press for '{key.name}' ran its stroke out over where its row may stand; "
                              "pressing from lower")
                    return
            low, high = np.subtract(span, self.keyboard.travel_mm / 1000)
            if stop is None or not low - KEY_BOTTOM_TOL_M <= stop <= high + KEY_BOTTOM_TOL_M:
                off = 0.0 if stop is None else (low - stop if stop < low else high - stop)
                self.note(f"a press for '{key.name}' found no key there (it stopped "
                          f"{'nowhere' if stop is None else f'{off * 1000:.1f} mm below a key bottom'})")
                self._moved = True
                return
            self._silent[key.index] = self._silent.get(key.index, 0) + 1
            if self._silent[key.index] >= DEAD_AFTER:
                self.avoid.add(key.index)
                self.note(f"the '{key.name}' key registered nothing in {DEAD_AFTER} presses: a dead key, avoided")
            else:
                self.note(f"a press on '{key.name}' registered nothing (a lost keystroke?); pressing again")
            return
        self._silent[key.index] = 0

    def _check_chatter(self, key: Key, events: list[KeyEvent]) -> None:
        downs = sum(e.down and e.key_index == key.index for e in events)
        if downs <= 1:
            return
        if self.caps_lock is not None and key.index == self.caps_lock.key.index:
            # Each press toggles it more than once: no press can be trusted to leave it as wanted, so it
            # is avoided, and the capitals that would have used it get their Shifts (plan_strokes).
            self.avoid.add(key.index)
            self.note(f"one press on '{key.name}' registered {downs} times (a chattering switch?); "
                      "capitals are typed with Shift")
        else:
            self.note(f"one press on '{key.name}' registered {downs} times (a chattering switch?); the extra "
                      "characters are erased")

    # -- fingers on their way up ------------------------------------------------------------------
    def _is_clear(self, arm: str) -> bool:
        """Whether `arm`'s finger is clear of the key tops (a rising one may be, before it is settled;
        a lowered one is not)."""
        r = self._rising.get(arm)
        return arm not in self._lowered and (r is None or self.driver.press_extension(arm) <= r.clear_at + 1e-4)

    def _top_of(self, key: Key, arm: str) -> float | None:
        """The height of `key`'s top as `arm`'s presses found it: the highest of the keys that arm pressed
        in its row, its own presses included (keyboards tilt, and keycaps are sculpted, row by row).
        In a row that arm has not pressed yet, the most its felt rows let it stand (_top_span); None
        where no press of that arm has told. The row's highest, not the key's own alone: a press
        whose keystroke came late (the fingertip already deeper) puts its key's top low (laptop-b seed
        501 randomised: 'm' 1.1 mm under the four keys beside it, and the finger waiting over it pressed
        it early). Only `arm`'s own: the other arm's forward kinematics puts the same key top
        millimetres higher or lower (laptop-a seed 131 randomised: 2.1 mm), and a finger lowered by the
        other arm's height pressed its key before its turn."""
        return self._top_and_felt(key, arm)[0]

    def _top_and_felt(self, key: Key, arm: str) -> tuple[float | None, bool]:
        """_top_of, and whether `arm` has pressed in `key`'s row (the top is its, not an estimate's)."""
        rows = self._felt_rows(key, arm)
        span = self._span(rows, self._under[arm].get(key.index))
        return (None, False) if span is None else (span[1], 0 in rows)

    def _top_span(self, key: Key, arm: str) -> tuple[float, float] | None:
        """The lowest and the highest `key`'s top may stand, as far as `arm`'s presses tell (None where
        none has): its row's top where that arm has pressed in it; elsewhere what each felt row's top
        allows, given how much higher a row may stand than the one in front of it and than the one
        behind it (_rises), the narrowest of those. (A silent press on a tilted keyboard's front row,
        not pressed yet, stops at a key bottom 3.9 mm under the home row's at 10 degrees: a key, not
        "no key there".) Lower than the most a press that ran its stroke out over it left it (_under)."""
        return self._span(self._felt_rows(key, arm), self._under[arm].get(key.index))

    def _span(self, rows: dict[int, float], under: float | None = None) -> tuple[float, float] | None:
        """_top_span from a key's felt rows (_felt_rows) and the most its top may stand (`under`)."""
        if 0 in rows:
            return rows[0], rows[0]
        if not rows:
            return None
        back, front, _ = self._rises()
        # (r > 0: the felt row is behind the key's.)
        low = max(z - (back if r > 0 else front) * abs(r) for r, z in rows.items())
        high = min(z + (front if r > 0 else back) * abs(r) for r, z in rows.items())
        if under is not None:
            high = min(high, under)
        return min(low, high), high

    def _rises(self) -> tuple[float, float, bool]:
        """How much higher a row may stand than the one in front of it, and than the one behind it: at
        least ROW_RISE_M (keycaps sculpted row by row), or as much as any two rows an arm has felt rise
        that way (a keyboard's tilt is the keyboard's: the first Backspace, on the number row, tells the
        left arm too). Until some arm has felt two rows (only calibration's home row), a row may stand
        as much higher than the one in front of it as on the steepest keyboard (STEEPEST_TILT_DEG: 5.1 mm
        a row; 15 degrees put the number row 10.2 mm over the home row, and a finger 9 mm over it came to
        rest inside the first Backspace). And whether a rise is measured."""
        back = front = ROW_RISE_M
        measured = False
        for arm in ARMS:
            rows = self._felt_rows(self.backspace.key, arm)     # (rows from any one key: the rises are the same)
            measured = measured or len(rows) > 1
            for a in rows:
                for b in rows:
                    if a > b:                                   # (row a behind row b)
                        back = max(back, (rows[a] - rows[b]) / (a - b))
                        front = max(front, (rows[b] - rows[a]) / (a - b))
        if not measured:
            back = max(back, np.tan(np.radians(STEEPEST_TILT_DEG)) * self.keyboard.pitch[1] / 1000)
        return back, front, measured

    def _felt_rows(self, key: Key, arm: str) -> dict[int, float]:
        """Rows from `key`'s (signed, in key pitches) -> the highest top `arm`'s presses felt there."""
        rows: dict[int, float] = {}
        for i, z in self._tops[arm].items():
            r = round((self.keyboard.keys[i].center[1] - key.center[1]) / self.keyboard.pitch[1])
            rows[r] = max(z, rows.get(r, -np.inf))
        return rows

    def _raise(self, arm: str) -> None:
        """A lowered finger (_lower_waiting) goes back up unpressed, rising as a pressing one does: its arm
        moves or presses elsewhere once it is clear. (A key its last press is still rising from in the
        books keeps its record, clear by the stricter of the two extensions.)"""
        if self._lowered.pop(arm, None) is not None:
            self.driver.release(arm)
            clear_at, was = TYPING_HOVER_M - CLEAR_M, self._rising.get(arm)
            self._rising[arm] = _Rising(None, clear_at, []) if was is None else \
                replace(was, clear_at=min(was.clear_at, clear_at))

    def _lower_waiting(self) -> None:
        """The next stroke's arm, at rest over its key while this stroke's arm moves and presses: its
        finger goes down to LANDING_M above its key's top meanwhile, so that its own press, once this
        one's key has registered, has only the last millimetres to go. Only by the key tops its own arm's
        presses have found (_top_of, calibration's included), and as high as a top may stand over what
        a press of it said (_seen_late: laptop-b seed 9802 randomised, a finger over the space bar by its
        one press of it, read 0.4 mm late, put it down before its turn): a tilted keyboard's rows and
        sculpted keycaps are not at the one height the key frame has. Presses still follow one another (which finger pressed
        is known: one at a time); a lowered finger is not clear of the key tops, so its arm moves only
        once it is raised again (_raise). It may go down in its arm's last millimetres, as a press does
        (_arrive_for_press), and once its last press's finger is clear (that press stays in the books
        until the arm presses again: its key's bounces are not the other finger's)."""
        if self._upcoming is None:
            return
        arm, key, target = self._upcoming
        if arm in self._lowered or not self._is_clear(arm) or self.holding[arm] is not None or \
                any(a == arm for a, _ in self._pending) or \
                self.driver.motion_left(self._joints[arm]) > self._press_lead() + 1e-9 or \
                np.linalg.norm(self.tips.get(arm, target + 1) - target) >= 5e-4:
            return      # (a finger on its way to the key sets off as a press would: its arm's last millimetres)
        top = self._top_of(key, arm)      # (after the checks above: this runs every control tick)
        if top is None:
            return
        tip = self.driver.tip_positions()[arm]
        if np.linalg.norm(tip[:2] - target[:2]) > EARLY_PRESS_RADIUS_M:
            return      # (an arm late on its commands, or blocked: it presses as it would have)
        depth = min(float(tip[2]) - top - self._seen_late - LANDING_M, TYPING_HOVER_M - LANDING_M)
        if depth > 1e-3:
            self.driver.lower(arm, depth)
            self._lowered[arm] = (key, target)

    def _settle(self, arm: str, wait: bool, retire: bool = True) -> None:
        """Done with `arm`'s rising finger once it is clear (waited for, with `wait`): what the keyboard
        reported meanwhile is taken, and its key's events say whether that switch chattered (unless
        `retire` is False: the caller closes the books later). Called between presses only: a press's
        own loop reads the keystrokes it is waiting for."""
        if wait:
            self._raise(arm)
        r = self._rising.get(arm)
        if r is None or not (wait or self._is_clear(arm)):
            return
        if wait:
            self._take(wait_retracted(self.driver, arm, r.clear_at, self._send_during_press))
        if retire:
            self._retire(arm)

    def _retire(self, arm: str) -> None:
        """Close the books on `arm`'s last press (between presses: what the keyboard reported meanwhile
        is taken), its key's events telling whether that switch chattered."""
        self._take(self.driver.keystrokes())
        r = self._rising.pop(arm)
        if r.key is not None:
            self._check_chatter(r.key, r.events)

    def _wait_released(self, key: Key, arm: str) -> None:
        """`arm`'s finger is rising from `key`, which the other arm presses next: wait until the keyboard
        reports the key up, or at most until that finger is clear (a key still down then is held by
        something else: _check_stuck's). A press started on a key still down pushes it to its bottom
        and registers nothing: "   " on keyboard A, the arms taking turns on the space bar, lost its
        third space to a press that set off the tick the second registered."""
        self._take(self.driver.keystrokes())
        start = self.driver.time()
        while key.index in self._down_since and not self._is_clear(arm) and \
                self.driver.time() - start < press_timeout(self.driver):
            self.driver.advance(self.driver.control_dt)
            self._send_during_press()
            self._take(self.driver.keystrokes())

    def _settle_all(self, wait: bool = False, retire: bool = True) -> None:
        for arm in list(self._lowered) if wait else ():
            self._raise(arm)
        for arm in list(self._rising):
            self._settle(arm, wait, retire)

    def _relocate_by_looking(self) -> None:
        """The presses say the keyboard moved: with Shift let go and the arms home (out of the camera's
        view), look for it again; the keys hit from here on refine that."""
        self._moved = False
        if self.look_again is None or self.looks >= MAX_LOOKS:
            return
        self.looks += 1
        self._pending = []
        self._settle_all(wait=True)
        self._set_shift(None, "left")
        before = np.array([self.frame.x, self.frame.y, self.frame.yaw])
        try:
            pose = np.array(self.look_again(), float)
        except DetectionError as e:     # not found: the keystrokes' re-location goes on alone (a robot
            self.note(f"looked for the keyboard again and did not find it ({e})")   # fault is no such case)
            pose = None
        finally:
            self.tips = self.driver.tip_positions()
        if pose is not None:
            self.frame.reset_to(pose)
            self.nudge.clear()
            for under in self._under.values():     # (a press that ran out where the key was not)
                under.clear()
            self.note(f"looked for the keyboard again: {np.linalg.norm(pose[:2] - before[:2]) * 1000:.1f} mm and "
                      f"{np.degrees(abs(pose[2] - before[2])):.1f} deg from the key frame before")

    def _check_stuck(self) -> None:
        """A key that stays down after the finger left it (a jammed switch) makes the computer type on
        by itself: stop, with the fingers lifted, rather than type into that."""
        self._settle_all()
        held = {k.index for k in self.holding.values() if k is not None}
        now = self.driver.time()
        for index, since in self._down_since.items():
            if index not in held and now - since > STUCK_S:
                self._finish()
                name = self.keyboard.keys[index].name
                raise TypingAborted(f"the '{name}' key stays down after the finger left it (stuck); stopped so that "
                                    "it types nothing more", self.editor.text)

    # -- motions --------------------------------------------------------------------------------
    def _move(self, targets: dict[str, np.ndarray]) -> None:
        """Both arms (those not holding a key) in one motion, the torso free unless a key is held; waited for."""
        locked = any(self.holding.values())
        targets = {a: t for a, t in targets.items() if self.holding[a] is None}
        if not targets:
            return
        self._settle_all(wait=True)
        move_tips(self.driver, targets, lock_torso=locked, start_tips={a: self.tips[a] for a in self.tips})
        self.driver.wait_motion()
        self.tips.update(targets)

    def _release_unwanted(self, wanted: Key | None, arm_pressing: str, wait: bool = True) -> None:
        """Let go of any held key other than `wanted` held by the arm opposite `arm_pressing`. Without
        `wait` the finger goes on rising like one that pressed a key (_rising): the other arm may
        press meanwhile, and this one moves once it is clear of the key tops."""
        for arm, held in self.holding.items():
            if held is not None and (wanted is None or held.index != wanted.index or arm == arm_pressing):
                self.driver.release(arm)
                self.holding[arm] = None
                self._rising[arm] = _Rising(held, self._held_clear_at.pop(arm, 0.0), [])
                if held.index in self._down_since:      # down since it was let go, for _check_stuck
                    self._down_since[held.index] = self.driver.time()
                if wait:
                    self._settle(arm, wait=True)

    def _set_shift(self, wanted: Key | None, arm_pressing: str) -> None:
        """Hold `wanted` (a Shift key) with the arm opposite `arm_pressing`, or release Shift."""
        self._release_unwanted(wanted, arm_pressing)
        if wanted is None or self.holding[other(arm_pressing)] is not None:
            return
        arm = other(arm_pressing)
        self._settle(arm, wait=True)
        result = press_once(self.driver, arm, self.act, hold=True, foreign=frozenset(self._foreign(arm)))
        self._take(result.events)
        self._heard(wanted, result)
        downs = self._pressed_by(result)
        self._learn(downs, result.tip)
        self._aim_away(wanted, downs)
        self.wrong += sum(d.key_index != wanted.index for d in downs)
        if result.event is not None and result.event.key_index == wanted.index:
            self.holding[arm] = wanted
            self._held_clear_at[arm] = result.clear_at
        else:
            self.driver.release(arm)
            self._take(wait_retracted(self.driver, arm))

    def _press(self, stroke: Stroke) -> None:
        """Press the stroke's key and go on once the finger is on its way up (the other arm may press
        while it rises; this arm waits for it before it moves or presses again). A finger lowered
        over the key (_lower_waiting) presses on from there."""
        lowered = self._lowered.get(stroke.arm)
        if lowered is not None and np.linalg.norm(lowered[1] - self._over(stroke.key, stroke.arm)) < 5e-4:
            del self._lowered[stroke.arm]
            if stroke.arm in self._rising:       # (lowered only once that finger was clear)
                self._retire(stroke.arm)
        else:
            self._settle(stroke.arm, wait=True)
        o = other(stroke.arm)
        rising = self._rising.get(o)
        if rising is not None and rising.key is not None and rising.key.index == stroke.key.index:
            # The other finger is rising from this key (a run of spaces, the arms taking turns): its
            # press's events close now, or this press's keystroke would read as that one's chattering;
            # its finger is still waited for (its clear height stays). First the key comes back up.
            self._wait_released(stroke.key, o)
            self._retire(o)
            self._rising[o] = _Rising(None, rising.clear_at, [])
        # A keystroke counts once the finger could have reached the key's top as its arm's presses found
        # it (a row raised on a tilted keyboard registers before the 5 mm a flat one's would: its press
        # read its own keystroke as another's and ran on to the stroke's end).
        top = self._top_of(stroke.key, stroke.arm)
        start_z = self.tips[stroke.arm][2] if stroke.arm in self.tips else self._hover_z(stroke.key, stroke.arm)
        reach = start_z - top if top is not None else TYPING_HOVER_M
        # Down to a margin above the highest its key's top may stand, the finger is in the air (the real
        # arm, whose presses are slow, goes faster there); with nothing felt yet, all of it may be key.
        in_air = max(reach - self._seen_late - REACH_MARGIN_M, 0.0) if top is not None else 0.0
        result = press_once(self.driver, stroke.arm, self.act, each_tick=self._send_during_press,
                            wait_clear=False, foreign=frozenset(self._foreign(stroke.arm)),
                            min_extension=min(MIN_PRESS_EXTENSION_M, max(reach - REACH_MARGIN_M, REACH_MARGIN_M)),
                            in_air_m=in_air)
        self._take(result.events)
        top = result.key_top(self.act)
        if top is not None and result.event.key_index == stroke.key.index:
            self._tops[stroke.arm][stroke.key.index] = max(top, self._tops[stroke.arm].get(stroke.key.index, -np.inf))
        if result.event is not None:     # its key's events until it is clear say whether it chattered
            self._rising[stroke.arm] = _Rising(stroke.key, result.clear_at,
                                               [e for e in result.events if e.key_index == stroke.key.index])
        else:
            self._take(wait_retracted(self.driver, stroke.arm, 0.0, self._send_during_press))
        self._heard(stroke.key, result)
        downs = self._pressed_by(result)
        self._learn(downs, result.tip)
        self._aim_away(stroke.key, downs)
        self.wrong += sum(d.key_index != stroke.key.index for d in downs)

    def _next_for(self, arm: str, strokes: list[Stroke], after: int) -> np.ndarray | None:
        for s in strokes[after:]:
            if s.arm == arm:
                return self.hover(s.key, arm)
            if s.shift is not None and s.arm != arm:
                return self.hover(s.shift)
        return None

    def _presses_before(self, arm: str, strokes: list[Stroke], after: int, most: int = 2) -> list[np.ndarray]:
        """Where `arm` presses next (at most `most` keys), until the other arm's next stroke or a Shift."""
        out = []
        for s in strokes[after:]:
            if s.arm != arm or s.shift is not None or len(out) >= most:
                break
            out.append(self.hover(s.key, arm))
        return out

    def _outermost(self, arm: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Of two waiting points for `arm`, the one further out along the rows (its own side)."""
        sign = outwards(arm)
        return a if sign * self.frame.to_keyboard(a)[0][0] >= sign * self.frame.to_keyboard(b)[0][0] else b

    def _stroke(self, stroke: Stroke, strokes: list[Stroke], position: int) -> None:
        """Move for, then press, one stroke; the idle arm gets ready for what follows."""
        arm, idle = stroke.arm, other(stroke.arm)
        target = self._over(stroke.key, arm)
        self._settle_all()
        self._release_unwanted(stroke.shift, arm, wait=False)
        planned = position < len(strokes) and strokes[position] is stroke     # (not a correction's Backspace)
        after = strokes[position + 1] if planned and position + 1 < len(strokes) else None
        self._upcoming = None
        # (Not over the key this stroke presses, a space bar both arms use: that key's events are this press's.)
        if after is not None and after.arm == idle and after.shift is None and stroke.shift is None and \
                after.key.index != stroke.key.index:
            self._upcoming = (idle, after.key, self._over(after.key, idle))
        idle_goal = None
        shift_first = stroke.shift is not None and self.holding[idle] is None    # a Shift to press first
        if shift_first:
            idle_goal = self.hover(stroke.shift)
        elif self.holding[idle] is None:
            nxt = self._next_for(idle, strokes, position + 1)
            wait_at = nxt if nxt is not None else self.tips.get(idle)
            if wait_at is not None:
                idle_goal = self._clear_of(idle, wait_at, target)
                # (Clear of the keys this arm presses next, before the idle one's turn, too: it makes way
                # for them all at once, not again at each: "the" after a space, on a laptop's keyboard.)
                for later in self._presses_before(arm, strokes, position + 1) if planned else ():
                    idle_goal = self._outermost(idle, idle_goal, self._clear_of(idle, wait_at, later))
        try:
            self._move_overlapped(arm, target, idle, idle_goal, shift_first)
        except (IKError, _PathsCross):
            self._move_together(stroke, arm, target, idle, idle_goal)
        if stroke.shift is not None and self.holding[idle] is None:    # (a together move may have let go of it)
            # Shift goes down as its arm arrives, the key's arm maybe still on its way.
            self._arrive_for_press(idle, self.hover(stroke.shift))
            self._set_shift(stroke.shift, arm)
        self._arrive_for_press(arm, target)
        self._press(stroke)

    def _move_overlapped(self, arm: str, target: np.ndarray, idle: str, idle_goal: np.ndarray | None,
                         shift_first: bool) -> None:
        """The arms each on their own, the torso held: the pressing arm towards its key and the idle
        arm on towards its goal meanwhile, its motion going on through the press. An arm sets off
        once its path keeps clear of all that is left of the other's (_keeps_clear: an arm moving out
        of the way lets the other start as soon as it is far enough); an idle arm that
        cannot set off before the press sets off during it, when it can (not one going to the Shift
        that `shift_first` presses before the key). Returns with the arms still moving (the caller
        waits for each press's arm: _arrive_for_press). Raises _PathsCross when neither can make way,
        IKError when a goal is out of reach with the torso held."""
        driver, joints = self.driver, self._joints
        pending = [(arm, target)]
        if idle_goal is not None and self.holding[idle] is None:
            pending.append((idle, idle_goal))
        self._pending = [(who, goal) for who, goal in pending if np.linalg.norm(self.tips.get(who, goal + 1) - goal) >= 5e-4]
        lead = self._press_lead()
        waiting, since = len(self._pending), driver.time()
        while self._pending:
            self._send_pending()
            if not self._pending or (not shift_first and self._pending[0][0] == idle and
                                     driver.motion_left(joints[arm]) <= lead + 1e-9):
                break
            if len(self._pending) < waiting:
                waiting, since = len(self._pending), driver.time()
            # Each waits for the other, nothing will make way: both at rest, their fingers clear or one
            # lowered over its next key (it waits for this press, and this arm's way runs past it).
            # Or an arm has waited on for whatever reason: the moves together never wait on a way.
            if (not driver.moving() and all(self._is_clear(a) or a in self._lowered for a in ARMS)) or \
                    driver.time() - since > WAIT_FOR_WAY_S:
                self._pending = []
                raise _PathsCross()
            driver.advance(driver.control_dt)

    def _press_lead(self) -> float:
        """How long before its arm's motion ends a press sets off (_arrive_for_press): the finger's time
        from the hover height to LANDING_M above the key tops."""
        return (TYPING_HOVER_M - LANDING_M) / self.driver.model.press_speed

    def _arrive_for_press(self, arm: str, target: np.ndarray) -> None:
        """Wait until `arm` may press at `target`. The press sets off before the arm comes to rest (its
        last millimetre or so, within its key's footprint): the finger reaches the key tops once the arm
        has stopped over the key. Only where the encoders show the fingertip there too: an arm late on
        its commands, or blocked, is waited for as every motion is (the driver's arrival check)."""
        driver, joints = self.driver, self._joints[arm]
        lead, start = self._press_lead(), driver.time()
        while driver.motion_left(joints) > lead + 1e-9:
            if driver.time() - start > 10.0:
                raise DriverError("motion did not finish in time")
            self._send_pending()
            driver.advance(driver.control_dt)
        if np.linalg.norm(driver.tip_positions()[arm][:2] - target[:2]) > EARLY_PRESS_RADIUS_M:
            driver.wait_motion(joints)

    def _send_pending(self) -> None:
        """Set off each pending arm whose way is clear (see _move_overlapped); called between control
        ticks, presses included. A new path starts where the arm's last one ended: an arm still on its
        way finishes first."""
        for who, goal in list(self._pending):
            self._raise(who)
            if not self.driver.moving(self._joints[who]) and self._is_clear(who) and self._keeps_clear(who, goal):
                self._pending = [(a, g) for a, g in self._pending if a != who]
                path = self._plan(who, goal)
                times = self._timing(path)
                self.driver.move_path(path)
                self._paths[who] = path
                self._sent[who] = (times, self.driver.time())
                self.tips[who] = goal
        self._lower_waiting()

    def _send_during_press(self) -> None:
        try:
            self._send_pending()
        except IKError:
            pass        # out of reach with the torso held: the next stroke moves it with the torso

    def _plan(self, arm: str, goal: np.ndarray) -> list[dict[str, float]]:
        """The arm's path from where it is to `goal`, the torso held: the joint waypoints it will be
        sent on, kept while the arm stays where it is. The quicker of two: the straight fingertip line
        (IK every few millimetres from the last solution), and a straight line in joint space to the
        arm's pose for `goal` as solved from where typing started (_home_pose), where its fingertip
        keeps to the straight one (motion.joint_line). The first follows the IK's branch from pose to
        pose and can drift into a joint's limit (the others then turning fast to make up for it: a
        25 mm move timed at twice its largest joint change); the second comes back to one pose per
        key. Raises IKError where neither will do (the straight line winds: the IK jumping to another
        solution or turning a joint to and fro near the edge of the reach with the torso held): the
        motion with the torso free takes over."""
        q = self.driver.joint_positions()
        joints = [self.driver.model.torso_joint, *self.driver.model.arms[arm].joints]
        key = (arm, *np.round(goal, 5), *(round(q[j], 4) for j in joints))
        if key not in self._plans:
            if len(self._plans) > 64:
                self._plans.clear()
                self._distances.clear()     # keyed by the plans' identities
                self._times.clear()
            try:
                path = plan_tips(self.driver, {arm: goal}, lock_torso=True, start_tips=self.tips)
                timed = self._timed(q, path)
            except IKError as e:
                path, timed = str(e), None
            else:
                if self._winds(q, path, timed.duration):
                    path, timed = f"the {arm} arm's path to {np.round(goal, 3).tolist()} m winds with the torso held", None
            line = self._joint_line(arm, goal, len(path) if timed is not None else 1)
            if line is not None:
                line_timed = self._timed(q, line)
                if timed is None or line_timed.duration < timed.duration:
                    path, timed = line, line_timed
            if timed is not None and self.driver.speed_scale == 1.0:
                self._times[id(path)] = timed.waypoint_times(path)     # as _timing would time it (from here)
            self._plans[key] = path         # a failure too (its message): it is asked for again every tick
        if isinstance(self._plans[key], str):
            raise IKError(self._plans[key])
        return self._plans[key]

    def _joint_line(self, arm: str, goal: np.ndarray, at_least: int) -> list[dict[str, float]] | None:
        q = self.driver.joint_positions()
        seed = {n: (self._home_pose[n] if n in self._joints[arm] else q[n]) for n in self.driver.model.arm_joints}
        try:
            pose = self.driver.ik.solve_or_raise({arm: goal}, seed, lock_torso=True).q
        except IKError:
            return None
        return joint_line(self.driver, arm, pose, goal, at_least)

    def _timed(self, start: dict[str, float], path: list[dict[str, float]], scale: float = 1.0) -> JointPath:
        """The path from `start` (at rest) timed as the driver times it, at `scale` of the joints' limits."""
        model = self.driver.model
        return JointPath([{n: start[n] for n in path[-1]}] + path, model.velocity_limit * scale,
                         model.acceleration_limit * scale, 0.0, self.driver.control_dt)

    def _winds(self, start: dict[str, float], path: list[dict[str, float]], took: float | None = None) -> bool:
        """Whether a joint path takes more than WINDING times as long as its largest joint change
        alone would at the joints' limits (rest to rest): where a straight fingertip line makes the IK
        jump or turn a joint back and forth. Typing's moves take within 1-15% of that time."""
        model = self.driver.model
        names = list(path[-1])
        change = max(abs(path[-1][n] - start[n]) for n in names)
        shortest = rest_to_rest(change, model.velocity_limit, model.acceleration_limit)
        took = self._timed(start, path).duration if took is None else took
        return took > WINDING * shortest + 0.05

    def _smooth_between(self, arm: str, first: Key, then: Key) -> bool:
        """Whether `arm`, the torso held, goes from over `first` to over `then` without winding."""
        key = ("smooth", arm, first.index, then.index)
        if key not in self._judged:
            self._judged[key] = self._path_is_smooth(arm, first, then)
        return self._judged[key]

    def _path_is_smooth(self, arm: str, first: Key, then: Key) -> bool:
        a, b = self._planned_at(first, arm), self._planned_at(then, arm)
        start = self._rest_pose({arm: a})
        if start is None:
            return False
        q, path = start, []
        for f in np.linspace(0, 1, max(1, int(np.ceil(np.linalg.norm(b - a) / WAYPOINT_SPACING_M))) + 1)[1:]:
            try:
                q = self.driver.ik.solve_or_raise({arm: a + f * (b - a)}, q, lock_torso=True).q
            except IKError:
                return False
            path.append({j: q[j] for j in self.driver.model.arms[arm].joints})
        return not self._winds(start, path)

    def _still_to_pass(self, arm: str) -> tuple[list[dict[str, float]], np.ndarray, np.ndarray]:
        """The arm's path and, for each of its waypoints, from when until when (s from now) the arm
        may be near it: the path it is on, or where it is now (always) when it is not moving. Its
        progress is judged both by the clock (as it was sent) and by its encoders (the waypoint
        nearest to where it is): an arm late on its commands is given the later of the two."""
        q = self.driver.joint_positions()
        here = {j: q[j] for j in self.driver.model.arms[arm].joints}
        path = self._paths.get(arm)
        if path is None or not self.driver.moving(self._joints[arm]):
            return [{j: round(v, 4) for j, v in here.items()}], np.array([-np.inf]), np.array([np.inf])
        near = int(np.argmin([max(abs(w[j] - here[j]) for j in here) for w in path]))
        times, sent_at = self._sent[arm]
        now = self.driver.time()
        by_clock = times - (now - sent_at)
        by_encoders = times - times[near]
        self._lag[arm] = (max(now - sent_at - float(times[near]), self._behind(arm)), now)
        by_encoders[:near] = -np.inf        # behind it
        early, late = np.minimum(by_clock, by_encoders), np.maximum(by_clock, by_encoders)
        return path, *_spans(early, late)

    def _behind(self, arm: str) -> float:
        """How far (s) `arm` has lately been behind its commands, by its encoders (a slow or lagging arm:
        it will be late at the waypoints still to come too), forgotten at LAG_FORGET s a second."""
        lag, at = self._lag.get(arm, (0.0, 0.0))
        return max(lag - LAG_FORGET * (self.driver.time() - at), 0.0)

    def _timing(self, path: list[dict[str, float]]) -> np.ndarray:
        """When (s after it sets off from rest, where it is now) the arm passes each waypoint of `path`,
        timed as the driver will time it."""
        if id(path) not in self._times:
            self._times[id(path)] = self._timed(self.driver.joint_positions(), path,
                                                self.driver.speed_scale).waypoint_times(path)
        return self._times[id(path)]

    def _keeps_clear(self, arm: str, goal: np.ndarray) -> bool:
        """Whether `arm`, going straight from where it is to `goal` now, keeps its collision shapes
        CLEARANCE_M from the other arm's at every waypoint of both that the two may pass within
        TIME_SLACK_S (and the lag either arm has lately shown) of each other (the other's, for what is
        left of its path), or at all once one
        has stopped (where the fingertips stay FAR_MM apart along the rows, without looking closer).
        Timing the two paths lets an arm set off towards where the other is leaving."""
        o = other(arm)
        here = self.driver.tip_positions()
        def span(a, to):
            xs = self.frame.to_keyboard(np.array([here[a][:2], to[:2]]))[:, 0]
            return xs.min(), xs.max()
        mine = span(arm, goal)
        theirs = span(o, self.tips.get(o, here[o]))
        left, right = (mine, theirs) if arm == "left" else (theirs, mine)
        if right[0] - left[1] >= FAR_MM:
            return True
        path = self._plan(arm, goal)
        their_path, their_from, their_to = self._still_to_pass(o)
        key = (id(path), id(their_path) if len(their_path) > 1 else tuple(their_path[0].values()))
        if key not in self._distances:
            if len(self._distances) > 64:
                self._distances.clear()
            torso = self.driver.model.torso_joint
            self._distances[key] = self.clearance.between(
                {torso: self.driver.joint_positions()[torso]}, path, their_path)
        times = self._timing(path)
        my_from, my_to = _spans(times, times)
        slack = TIME_SLACK_S + max(self._behind(a) for a in ARMS)
        meet = (my_from[:, None] - slack <= their_to[None, :]) & (their_from[None, :] - slack <= my_to[:, None])
        return not meet.any() or float(self._distances[key][meet].min()) >= CLEARANCE_M

    def _move_together(self, stroke: Stroke, arm: str, target: np.ndarray, idle: str,
                       idle_goal: np.ndarray | None) -> None:
        """Both arms in one straight-line motion, the torso free unless a key is held (waited for): where
        their separate paths would cross, or a goal is out of reach with the torso held."""
        self._pending = []          # nothing left over from the separate motions sets off later
        self.driver.wait_motion()
        if idle_goal is not None and stroke.shift is None:   # this motion's clearance is not checked:
            idle_goal = self._clear_of(idle, idle_goal, target, exact=False)   # the idle arm well away
        targets = {arm: target, **({idle: idle_goal} if idle_goal is not None else {})}
        try:
            self._move(targets)
        except IKError:
            if any(self.holding.values()):
                # Out of reach with the torso held still for the held Shift: let go of it and move
                # both arms with the torso free (the Shift arm back over its Shift); _set_shift
                # presses it again.
                self._release_unwanted(None, arm)
                self._move({arm: target, **({idle: self.hover(stroke.shift)} if stroke.shift else {})})
            elif idle_goal is not None:
                # Both arms' goals together out of reach (they share the torso): the idle arm makes
                # room first (back over its reference key, or its Shift), then the pressing arm alone.
                a, l = reference_keys(self.keyboard)
                room = self.hover(stroke.shift) if stroke.shift is not None else self._clear_of(
                    idle, self.hover(a if idle == "left" else l), target)
                self._move({idle: room})
                self._move({arm: target})
            else:
                raise

    # -- the plan ---------------------------------------------------------------------------------
    def plan(self, text: str, avoid: frozenset[int] = frozenset()) -> list[Stroke]:
        """The strokes for `text` (plan_strokes), with keys near the split handed over where two
        keys in a row would put the hands too close together (_hand_over)."""
        self._judged = {}       # pairs of keys judged by _too_close and _smooth_between, for this plan
        return self._hand_over(plan_strokes(self.keyboard, text, avoid))

    def _hand_over(self, strokes: list[Stroke]) -> list[Stroke]:
        """Two keys in a row on the two arms' sides, HAND_OVER_PITCHES or nearer, too close for both
        hands at once (their collision shapes within CLEARANCE_M with the fingers over them: 't' then
        'h'), where the second arm could only go in once the first has left: one arm presses both,
        when one of the two keys lies within a key's pitch of the split (or is the space bar) and that
        arm's path between them, the torso held, does not wind. The later key is handed over first,
        the earlier only where that does not put it too close to the one before; Shift strokes keep
        their arms."""
        out = list(strokes)
        for i in range(len(out) - 1):
            a, b = out[i], out[i + 1]
            near = np.linalg.norm(np.subtract(a.key.center, b.key.center)) <= HAND_OVER_PITCHES * self.keyboard.pitch[0]
            if a.arm == b.arm or b.shift is not None or not near or not self._too_close(a, b):
                continue
            for j, arm in ((i + 1, a.arm), (i, b.arm)):
                s = out[j]
                first, then = (out[i].key, s.key) if j == i + 1 else (s.key, out[i + 1].key)
                if s.shift is None and self._near_split(s.key) and self._smooth_between(arm, first, then) and \
                        (j == i + 1 or i == 0 or out[i - 1].arm == arm or
                         not self._too_close(out[i - 1], replace(s, arm=arm))):
                    out[j] = replace(s, arm=arm)
                    break
        return out

    def _near_split(self, key: Key) -> bool:
        return spans_split(self.keyboard, key) or abs(key.center[0] - split_x(self.keyboard)) <= self.keyboard.pitch[0]

    def _rest_pose(self, targets: dict[str, np.ndarray]) -> dict[str, float] | None:
        """The arms over `targets`, the torso held where it is now; None out of reach."""
        q = self.driver.joint_positions()
        try:
            return self.driver.ik.solve_or_raise(targets, {n: q[n] for n in self.driver.model.arm_joints}, True).q
        except IKError:
            return None

    def _too_close(self, a: Stroke, b: Stroke) -> bool:
        if a.arm == b.arm:
            return False
        key = ("close", a.arm, a.key.index, b.key.index)
        if key not in self._judged:
            q = self._rest_pose({a.arm: self._planned_at(a.key, a.arm), b.arm: self._planned_at(b.key, b.arm)})
            self._judged[key] = q is not None and self.clearance.distance(q) < CLEARANCE_M
        return self._judged[key]

    # -- the job ----------------------------------------------------------------------------------
    def _check_reach(self, strokes: list[Stroke]) -> None:
        """Every key the text needs, within its arm's reach where the key frame puts it (the table as
        touched): a key out of reach stops the run before its first stroke, not in the middle."""
        q = self.driver.joint_positions()
        q = {n: q[n] for n in self.driver.model.arm_joints}
        needed = {(s.arm, s.key.index) for s in strokes} | {(self.backspace.arm, self.backspace.key.index)}
        needed |= {(other(s.arm), s.shift.index) for s in strokes if s.shift is not None}
        if self.caps_lock is not None and any(s.caps for s in strokes):
            needed.add((self.caps_lock.arm, self.caps_lock.key.index))
        backspace = (self.backspace.arm, self.backspace.key.index)
        for arm, index in sorted(needed, key=lambda n: n != backspace):     # Backspace first: see below
            key = self.keyboard.keys[index]
            try:
                self.driver.ik.solve_or_raise({arm: self.hover(key, arm)}, q)
            except IKError as e:
                # What calibration typed is erased first where Backspace is in reach, so that the computer
                # shows what it showed before the run ("nothing was typed" said so while 'al' stood).
                if (arm, index) != backspace:
                    self._erase_back_to(self.keep)
                    self._finish()
                raise TypingAborted(f"the '{key.name}' key is out of the {arm} arm's reach where the keyboard "
                                    f"lies ({e}); nothing of the text was typed", self.editor.text) from None

    def _right_now(self, text: str) -> int:
        """How much of the typed text is right: the longest prefix it shares with `text`. Kept as it
        goes (the text only changes at its end), so a long text costs the same per character throughout."""
        chars = self.editor.chars
        r = min(self._right, self.editor.low_water)
        while r < len(chars) and r < len(text) and chars[r] == text[r]:
            r += 1
        self._right = r
        self.editor.low_water = len(chars)
        return r

    def type_text(self, text: str, progress=None) -> TypingReport:
        avoid = frozenset(self.avoid)
        strokes = self.plan(text, avoid)                     # raises before anything moves
        self.tips = self.driver.tip_positions()
        self._check_reach(strokes)
        start = self.driver.time()
        last_len = -1
        # What calibration typed ('a', 'l') is erased first, even where the text starts the same way,
        # so every character of the text is typed in the measured time; those Backspaces are not
        # corrections of typing mistakes, and keystrokes count from here.
        cleaning = len(self.editor.chars) > self.keep
        cleaning_budget = len(self.editor.chars) - self.keep + MAX_TRIES_PER_CHAR
        self._right, self.editor.low_water = 0, 0
        begun_at = self._right_now(text) if not cleaning else min(self.keep, self._right_now(text))
        # Strokes made while the text is right up to character i: a try at it and, when it comes out
        # wrong, the Backspaces after it. Counted per character for the whole text, so a character that
        # keeps coming out wrong ends the run (a counter reset whenever the text's length changed
        # never tripped: wrong, Backspace, wrong, ... went on for ever).
        strokes_at: dict[int, int] = {}
        keystrokes_before = self.editor.keystrokes
        while True:
            n = len(self.editor.chars)
            if cleaning and n <= self.keep:
                cleaning = False
            right = self._right_now(text)
            if not cleaning and right == n == len(text):
                if self._caps_to_turn_off():
                    continue
                # Done once every finger is up and every key open, and the text is still right: the last
                # keystrokes may still be on their way (keyboard E seed 2, a chattering 'o': its echo came
                # after the 'x' that ends "fox", and "foxo" was left standing).
                self._finish()
                if self._right_now(text) == len(self.editor.chars) == len(text):
                    break
                continue
            if n != last_len:
                last_len = n
                if progress:
                    progress(self.editor.text)
            self._check_stuck()
            if self._moved:
                self._relocate_by_looking()
            key = -1 if cleaning else right
            strokes_at[key] = strokes_at.get(key, 0) + 1
            if cleaning and strokes_at[key] > cleaning_budget or \
                    not cleaning and strokes_at[key] > 2 * MAX_TRIES_PER_CHAR:
                self._erase_back_to(self.keep if cleaning else right)
                self._finish()
                where = "erasing what calibration typed" if cleaning else f"character {right + 1}"
                raise TypingAborted(f"gave up after {MAX_TRIES_PER_CHAR} tries at {where}", self.editor.text)
            if self.avoid != avoid:         # a key died: type its characters another way, if there is one
                avoid = frozenset(self.avoid)
                try:
                    strokes = self.plan(text, avoid)
                    if self.backspace.key.index in avoid:
                        raise TypingError("the Backspace key does not register")
                except TypingError as e:
                    if self.backspace.key.index not in avoid:    # (the wrong try before a dead key was found)
                        self._erase_back_to(right)
                    self._finish()
                    raise TypingAborted(str(e), self.editor.text) from None
            if not cleaning and right == n:
                if self._caps_wrong_for(strokes[n]):
                    if not strokes[n].caps and not self._caps_ours:
                        self._note_caps_pressed_off()
                    self._caps_ours = strokes[n].caps
                    self._stroke(self.caps_lock, strokes, n)
                    self._caps_found_on = False
                    self._check_caps_light()
                else:
                    self._stroke(strokes[n], strokes, n)
            else:
                self.corrections += not cleaning
                self._stroke(self.backspace, strokes, n)
        if progress:
            progress(self.editor.text)
        return TypingReport(text, self.editor.text, self.editor.keystrokes - keystrokes_before, self.wrong,
                            self.corrections, self.driver.time() - start, list(self.events), begun_at)

    def _caps_wrong_for(self, stroke: Stroke) -> bool:
        """Whether Caps Lock must be pressed before `stroke`: its letter wants Caps Lock the other way
        from the computer's (the text's capitals with no Shift on the other side; Caps Lock put on by
        a stray press, which would turn every later letter into a capital)."""
        return self.caps_lock is not None and self.caps_lock.key.index not in self.avoid and stroke.key.is_letter and \
            self.editor.caps_lock != stroke.caps

    def _check_caps_light(self) -> None:
        """After a press of Caps Lock, where the keyboard's light tells (the real robot's key device): it
        follows the editor's Caps Lock within CAPS_LIGHT_WAIT_S. A light that does not says the computer
        takes the key for something else (Caps Lock remapped, as many users have it): the editor, which
        is typing's only model of the computer, takes the light's word, and Caps Lock is avoided (the
        capitals get their Shifts)."""
        if self.caps_lock is None or self.driver.caps_lock_on() is None:
            return
        start = self.driver.time()
        while self.driver.caps_lock_on() != self.editor.caps_lock and self.driver.time() - start < CAPS_LIGHT_WAIT_S:
            self.driver.advance(self.driver.control_dt)
            self._send_during_press()
        light = self.driver.caps_lock_on()
        if light is not None and light != self.editor.caps_lock:
            self.editor.caps_lock = light
            self.avoid.add(self.caps_lock.key.index)
            self.note("Caps Lock's light did not follow its key (the computer takes it for another key?); "
                      "capitals are typed with Shift")

    def _note_caps_pressed_off(self) -> None:
        """Say why typing presses off a Caps Lock the text did not put on: on at the start, or a stray press."""
        self.note(CAPS_LOCK_FOUND_ON if self._caps_found_on else STRAY_CAPS_LOCK)
        self._caps_found_on = False

    def _caps_to_turn_off(self) -> bool:
        """At the end, Caps Lock is left off, as the computer was found: one more press, a few tries."""
        if self.caps_lock is None or not self.editor.caps_lock or self._caps_tries >= MAX_TRIES_PER_CHAR:
            return False
        if not self._caps_ours and not self._caps_tries:
            self._note_caps_pressed_off()
        self._caps_tries += 1
        self._stroke(self.caps_lock, [], 0)
        return True

    def _erase_back_to(self, length: int) -> None:
        """Before giving up, take back what is wrong (a few Backspaces, as far as they reach), so the
        computer is left with a right beginning of the text rather than a wrong character. A robot fault
        meanwhile is reported as what stopped the run."""
        for _ in range(len(self.editor.chars) - length + 2):
            if len(self.editor.chars) <= length:
                return
            try:
                self._stroke(self.backspace, [], len(self.editor.chars))
            except IKError:
                return

    def _finish(self) -> None:
        """Let go of any held key and wait for the last releases. The last presses' books stay open
        until then: a chattering switch closes again after its release has been reported, which a
        keyboard debouncing its releases reports once the switch has stayed open a while (the echo of
        the text's last key came after its finger was clear, was erased, and no note said why)."""
        self._settle_all(wait=True, retire=False)
        self._set_shift(None, "left")
        self.driver.wait_motion()
        self.driver.advance(0.05)
        self._take(self.driver.keystrokes())
        for arm in list(self._rising):
            self._retire(arm)


def type_text(driver: Driver, keyboard: Keyboard, frame: KeyFrame, text: str, editor: Editor | None = None,
              progress=None) -> TypingReport:
    return Typewriter(driver, keyboard, frame, editor).type_text(text, progress)
