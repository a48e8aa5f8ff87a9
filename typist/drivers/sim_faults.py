"""Faults injected into the simulated world: what goes wrong at a real desk, on cue and seeded.

This is the simulator's side only. typist's robot-facing code never sees these objects: it has to notice
each fault from what a real robot senses (keystroke events, camera images and their time stamps, joint
encoders) and respond on its own.

Spec strings (the CLI's `--fault`, repeatable):

    bump@N:MM,DEG      the keyboard is knocked MM mm (direction drawn from the seed) and turned DEG degrees
    dead:KEY           KEY's switch never registers
    sticky:KEY         KEY stays down once pressed
    chatter:KEY        KEY's switch bounces as it opens: every press registers twice
    lose@N             the next keystroke (down and up) never reaches the computer
    late@N             the next keystroke reaches it LATE_S late
    camera:black@N     the next CAMERA_FAULT_FRAMES images are black
    camera:frozen@N    ... are the same old image again (its time stamp does not move)
    camera:none@N      ... do not come at all
    stall:ARM@N        the arm is blocked where it is (its joints no longer follow their commands)
    lag:ARM            the arm follows its commands late (a first-order lag of LAG_TAU_S)

N counts what the run has done: for `typist type`, before character N of the text (0-based; faults at 0
start before calibration); for `calibrate` and `bench`, after N keystrokes of the calibration.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..keyboard import Keyboard

LATE_S = 1.0                  # a late keystroke arrives this long after the switch closed
CAMERA_FAULT_FRAMES = 5       # images affected by one camera fault
LAG_TAU_S = 0.12              # a lagging arm's time constant
CHATTER_GAP_S = 0.012         # a chattering switch opens and closes again this soon (past the debounce)
MAX_BUMP_MM = 30.0
MAX_BUMP_DEG = 10.0

_SPEC = re.compile(r"""^(?:
      bump@(?P<bump_at>\d+):(?P<mm>[-+0-9.eE]+),(?P<deg>[-+0-9.eE]+)
    | (?P<keykind>dead|sticky|chatter):(?P<key>[^@\s](?:[^@]*[^@\s])?)
    | (?P<eventkind>lose|late)@(?P<event_at>\d+)
    | camera:(?P<camera>black|frozen|none)@(?P<camera_at>\d+)
    | stall:(?P<stall_arm>left|right)@(?P<stall_at>\d+)
    | lag:(?P<lag_arm>left|right)
)$""", re.X)
USAGE = ("bump@N:MM,DEG, dead:KEY, sticky:KEY, chatter:KEY, lose@N, late@N, camera:black@N, camera:frozen@N, "
         "camera:none@N, stall:ARM@N or lag:ARM")


class FaultSpecError(ValueError):
    """A --fault spec that does not parse or does not fit the keyboard or text."""


@dataclass(frozen=True)
class Fault:
    spec: str
    kind: str
    at: int = 0                     # the count (characters or keystrokes) at which it starts
    key: str | None = None          # dead / sticky / chatter
    arm: str | None = None          # stall / lag
    camera: str | None = None       # black / frozen / none
    shift_mm: float = 0.0           # bump
    turn_deg: float = 0.0


def parse_fault(spec: str, keyboard: Keyboard, limit: int | None = None) -> Fault:
    """One --fault spec, checked against the keyboard (KEY must be one of its keys) and, where given,
    the number of characters of the text (`limit`): an N past its end would never happen."""
    m = _SPEC.match(spec.strip().lower())
    if m is None:
        raise FaultSpecError(f"--fault '{spec}' is not a fault; use one of {USAGE}")
    g = m.groupdict()
    if g["bump_at"] is not None:
        try:
            mm, deg = float(g["mm"]), float(g["deg"])
        except ValueError:
            raise FaultSpecError(f"--fault '{spec}': MM and DEG must be numbers (bump@N:MM,DEG)") from None
        if not (math.isfinite(mm) and 0 <= mm <= MAX_BUMP_MM and math.isfinite(deg) and abs(deg) <= MAX_BUMP_DEG):
            raise FaultSpecError(f"--fault '{spec}': a bump moves the keyboard 0-{MAX_BUMP_MM:g} mm and turns it "
                                 f"at most {MAX_BUMP_DEG:g} degrees")
        fault = Fault(spec, "bump", int(g["bump_at"]), shift_mm=mm, turn_deg=deg)
    elif g["keykind"] is not None:
        name = g["key"]
        if not keyboard.named(name):
            raise FaultSpecError(f"--fault '{spec}': the keyboard '{keyboard.name}' has no key '{name}'")
        fault = Fault(spec, g["keykind"], 0, key=name)
    elif g["eventkind"] is not None:
        fault = Fault(spec, g["eventkind"], int(g["event_at"]))
    elif g["camera"] is not None:
        fault = Fault(spec, "camera", int(g["camera_at"]), camera=g["camera"])
    elif g["stall_arm"] is not None:
        fault = Fault(spec, "stall", int(g["stall_at"]), arm=g["stall_arm"])
    else:
        fault = Fault(spec, "lag", 0, arm=g["lag_arm"])
    if limit is not None and fault.at >= max(limit, 1):
        raise FaultSpecError(f"--fault '{spec}': character {fault.at} is past the end of the "
                             f"{limit}-character text (N counts from 0)")
    return fault


@dataclass
class _Active:
    fault: Fault
    started: float | None = None        # sim time it took effect
    details: dict = field(default_factory=dict)
    pending: bool = True


class SimFaults:
    """The faults of one simulated run, wired into its world and driver (SimDriver calls the hooks).

    `reached(n)` tells it how far the run has got (characters typed right, or keystrokes delivered);
    each fault starts when its N is reached."""

    def __init__(self, world, faults: list[Fault], seed: int, count: str = "characters"):
        self.world = world
        self.count = count
        self.rng = np.random.default_rng([seed, 7])
        self.active = [_Active(f) for f in faults]
        self._held: list = []            # (due time, event) for late keystrokes, and chatter's echoes
        self._drop: dict[int, int] = {}  # key index -> key-ups still to drop (a lost keystroke's release)
        self._arm_event: list[_Active] = []     # lose/late faults waiting for the next key-down
        self.camera_left = 0
        self.camera_mode: str | None = None
        self._frozen = None              # (image, stamp) a frozen camera keeps returning
        self.stalled: set[str] = set()
        self.lagging: set[str] = {f.arm for f in faults if f.kind == "lag"}
        self.keystrokes_delivered = 0
        for a in self.active:
            if a.fault.kind in ("dead", "sticky", "chatter", "lag"):
                self._start(a)

    # -- progress -----------------------------------------------------------------------------
    def reached(self, n: int) -> None:
        for a in self.active:
            if a.pending and a.fault.at <= n:
                self._start(a)

    def _start(self, a: _Active) -> None:
        a.pending = False
        a.started = self.world.time
        f, w = a.fault, self.world
        if f.kind == "bump":
            direction = self.rng.uniform(0, 2 * math.pi)
            dx, dy = f.shift_mm / 1000 * math.cos(direction), f.shift_mm / 1000 * math.sin(direction)
            w.bump_keyboard(dx, dy, math.radians(f.turn_deg))
            a.details = {"dx_mm": round(dx * 1000, 2), "dy_mm": round(dy * 1000, 2), "turn_deg": f.turn_deg}
        elif f.kind in ("dead", "sticky", "chatter"):
            indices = [w.keyboard.find(f.key).index]     # the main key of that name (not the numpad's)
            getattr(w, f"{f.kind}_keys").update(indices)
            a.details = {"keys": len(indices)}
        elif f.kind in ("lose", "late"):
            self._arm_event.append(a)
        elif f.kind == "camera":
            self.camera_left, self.camera_mode, self._frozen = CAMERA_FAULT_FRAMES, f.camera, None
            a.details = {"frames": CAMERA_FAULT_FRAMES}
        elif f.kind == "stall":
            self.stalled.add(f.arm)

    # -- keystrokes between keyboard and computer ---------------------------------------------------
    def deliver(self, events: list, now: float) -> list:
        """The keyboard's events as the computer gets them: some lost, some late, some doubled."""
        from .base import KeyEvent
        out = []
        for ev in events:
            if not ev.down and self._drop.get(ev.key_index):
                self._drop[ev.key_index] -= 1
                continue
            if ev.down and self._arm_event:
                a = self._arm_event.pop(0)
                a.details = {"key": ev.name, "keystroke_time_s": round(ev.time, 3)}
                if a.fault.kind == "lose":
                    self._drop[ev.key_index] = self._drop.get(ev.key_index, 0) + 1
                    continue
                self._held.append((ev.time + LATE_S, KeyEvent(ev.key_index, ev.name, True, ev.time + LATE_S)))
                self._drop[ev.key_index] = self._drop.get(ev.key_index, 0) + 1   # its release comes late too
                self._held.append((ev.time + LATE_S + 0.05, KeyEvent(ev.key_index, ev.name, False,
                                                                    ev.time + LATE_S + 0.05)))
                continue
            out.append(ev)
            if not ev.down and ev.key_index in self.world.chatter_keys:    # it bounces as it opens
                t = ev.time + CHATTER_GAP_S
                self._held.append((t, KeyEvent(ev.key_index, ev.name, True, t)))
                self._held.append((t + CHATTER_GAP_S, KeyEvent(ev.key_index, ev.name, False, t + CHATTER_GAP_S)))
        due = sorted((h for h in self._held if h[0] <= now), key=lambda h: h[0])
        self._held = [h for h in self._held if h[0] > now]
        out = sorted(out + [ev for _, ev in due], key=lambda e: e.time)
        self.keystrokes_delivered += sum(e.down for e in out)
        if self.count == "keystrokes":
            self.reached(self.keystrokes_delivered)
        return out

    # -- camera -----------------------------------------------------------------------------------
    def camera(self, grab):
        """(image or None, time stamp) as the faulty camera gives it; `grab` takes a good one."""
        if self.camera_left <= 0:
            return grab()
        self.camera_left -= 1
        if self.camera_mode == "none":
            return None, None
        image, stamp = grab()
        if self.camera_mode == "black":
            return np.zeros_like(image), stamp
        if self._frozen is None or self._frozen[0].shape != image.shape:
            self._frozen = (image, stamp)
        return self._frozen[0].copy(), self._frozen[1]

    # -- report -----------------------------------------------------------------------------------
    def report(self) -> list[dict]:
        out = []
        for a in self.active:
            f = a.fault
            entry = {"spec": f.spec, "kind": f.kind, "at": f.at, "counting": self.count,
                     "injected": a.started is not None and (f.kind not in ("lose", "late") or bool(a.details)),
                     "sim_time_s": None if a.started is None else round(a.started, 3), **a.details}
            out.append(entry)
        return out
