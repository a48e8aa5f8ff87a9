"""The key frame: where the keyboard is, as learned from keys the robot actually pressed.

Each registered keystroke pairs a point the fingertip reached (base frame, by forward kinematics at the
moment of actuation) with the centre of the key that registered (keyboard frame, from the layout). Two
such pairs, the reference keys 'A' and 'L', fix a rigid planar transform; every later confirmed
keystroke refines it by least squares (2-D Kabsch, no scale: the layout gives the scale).

A press registers anywhere on the keycap, so each pair is known only to within about half a key. The
scale check uses exactly that: if the measured distance between the two reference presses disagrees
with the layout's by more than the two keys' half-widths together (plus the arms' few millimetres of
forward-kinematics error), the layout (or its pitch) is wrong for this keyboard.

Pressing where the frame predicts a key's centre and getting that key confirms the frame only to within
the key; a wrong key says much more: the press point lay inside *that* key. So the refit keeps the
reference fit unless some press is inconsistent with it, and then moves the frame just enough to put
every press point inside the footprint of the key it registered (least squares on the distances
outside the footprints, with a weak pull towards the reference fit).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .keyboard import Key, Keyboard, keyboard_to_base_xy

FOOTPRINT_MARGIN_MM = 1.5     # a press this close to a key's edge counts as outside it
PRIOR_WEIGHT = 0.02            # pull towards the reference fit, per mm of offset
WINDOW = 48                    # presses the refit uses: the newest ones
MOVED_MM = 4.0                 # a press the best fit leaves this far outside its key: the keyboard moved
ARM_ERROR_MM = 4.0             # how far forward kinematics may put a press point (joint zero offsets)


class KeyFrameError(ValueError):
    """The presses contradict the layout: wrong layout, wrong pitch, or not a rigid keyboard."""


@dataclass
class KeyFrame:
    """Keyboard frame (mm; x right, y back) -> base frame (m) on the key-top plane."""
    x: float                    # base-frame position of the keyboard-frame origin (m)
    y: float
    yaw: float                  # rad; at 0 the keyboard's x axis is the robot's -y
    top_z: float                # key tops at rest, base frame (m)
    pairs: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)   # (keyboard mm, base xy m)
    keys: list[Key] = field(default_factory=list)
    prior: tuple[float, float, float] | None = None      # the reference fit (or the last re-location)
    relocations: list[dict] = field(default_factory=list)   # each time the keyboard was found to have moved

    def to_base(self, xy_mm) -> np.ndarray:
        """Keyboard-frame point(s) in mm -> base-frame xy in m."""
        return keyboard_to_base_xy(xy_mm, self.x, self.y, self.yaw)

    def to_keyboard(self, xy_m) -> np.ndarray:
        """Base-frame xy (m) -> keyboard-frame mm."""
        p = np.atleast_2d(np.asarray(xy_m, float))[:, :2] - [self.x, self.y]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.stack([p[:, 0] * s - p[:, 1] * c, p[:, 0] * c + p[:, 1] * s], axis=1) * 1000.0

    def key_target(self, key: Key, hover: float = 0.0) -> np.ndarray:
        """Base-frame xyz over the centre of `key`, `hover` m above its top."""
        return np.array([*self.to_base(key.center)[0], self.top_z + hover])

    def add(self, key: Key, tip_xy: np.ndarray) -> None:
        """Record a registered keystroke (the key and where the fingertip was) and refit. A press the
        refit leaves well outside its key says the keyboard itself moved (a bumped desk): the frame is
        then re-located from that press on (see `relocations`)."""
        self.pairs.append((np.asarray(key.center, float), np.asarray(tip_xy, float)[:2]))
        self.keys.append(key)
        if len(self.pairs) > WINDOW:        # the newest presses say where the keyboard is now; a bounded
            del self.pairs[0], self.keys[0]     # window keeps each refit's cost flat over a long text
        if len(self.pairs) == 2 and self.prior is None:
            self.x, self.y, self.yaw = _fit([k for k, _ in self.pairs], [b for _, b in self.pairs])
            self.prior = (self.x, self.y, self.yaw)
        elif self.prior is not None and len(self.pairs) > 1:
            self._refit()
            off = float(np.linalg.norm(self.outside_mm()[-1]))
            if off > MOVED_MM:
                self._relocate(key, np.asarray(tip_xy, float)[:2], off)

    def _relocate(self, key: Key, tip: np.ndarray, off_mm: float) -> None:
        """Start again from the newest press: the keyboard shifted so that its key's centre is under
        that press (within half a key of the truth); later presses refine it, turn included."""
        before = np.array([self.x, self.y])
        rotated = self.to_base(key.center)[0] - before     # the key's centre relative to the origin
        self.x, self.y = (float(v) for v in tip - rotated)
        self.prior = (self.x, self.y, self.yaw)
        self.pairs, self.keys = self.pairs[-1:], self.keys[-1:]
        self.relocations.append({"outside_mm": round(off_mm, 1),
                                 "moved_mm": round(float(np.linalg.norm(np.array([self.x, self.y]) - before)) * 1000, 1)})

    def reset_to(self, params: tuple[float, float, float]) -> None:
        """Start again from a pose measured some other way (the camera, looking again)."""
        self.x, self.y, self.yaw = (float(v) for v in params)
        self.prior = (self.x, self.y, self.yaw)
        self.pairs, self.keys = [], []

    def outside_mm(self, params=None) -> np.ndarray:
        """For each press, the vector (mm, keyboard frame) from the footprint of the key it registered
        (shrunk by a margin) to the press point: zero when the frame explains the press."""
        frame = self if params is None else KeyFrame(*params, self.top_z)
        tips = frame.to_keyboard(np.array([b for _, b in self.pairs]))
        centre = np.array([k.center for k in self.keys], float)
        a = np.radians([k.angle_deg for k in self.keys])
        c, s = np.cos(a), np.sin(a)
        half = np.maximum(np.array([k.size for k in self.keys], float) / 2 - FOOTPRINT_MARGIN_MM, 0.5)
        d = tips - centre
        local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
        r = local - np.clip(local, -half, half)
        return np.stack([c * r[:, 0] - s * r[:, 1], s * r[:, 0] + c * r[:, 1]], axis=1)

    def _refit(self) -> None:
        prior = np.array(self.prior)
        params = np.array([self.x, self.y, self.yaw])
        scale = np.array([1000.0, 1000.0, 150.0]) * PRIOR_WEIGHT   # m, m, rad -> comparable mm

        def residual(p):
            return np.concatenate([self.outside_mm(p).ravel(), (p - prior) * scale])
        r = residual(params)
        for _ in range(10):       # Gauss-Newton, numerical Jacobian (3 parameters), with a line search:
            # the distances outside the footprints are hinges, and a full step can overshoot far
            jac = np.stack([(residual(params + dp) - r) / 1e-6 for dp in np.eye(3) * 1e-6], axis=1)
            step = np.linalg.lstsq(jac, -r, rcond=None)[0]
            cost = float(r @ r)
            for _ in range(12):
                trial = residual(params + step)
                if float(trial @ trial) < cost:
                    break
                step = step / 2
            else:
                break                   # no step downhill: converged
            params, r = params + step, trial
            if np.max(np.abs(step)) < 1e-7:
                break
        self.x, self.y, self.yaw = (float(v) for v in params)

    def residuals_mm(self) -> np.ndarray:
        """Distance of each recorded press from its key's centre under the current fit."""
        if not self.pairs:
            return np.zeros(0)
        kb = np.array([k for k, _ in self.pairs])
        base = np.array([b for _, b in self.pairs])
        return np.linalg.norm(self.to_base(kb) - base, axis=1) * 1000


def _fit(kb_mm: list[np.ndarray], base_m: list[np.ndarray]) -> tuple[float, float, float]:
    """Least-squares rigid transform taking keyboard points onto base points (2-D Kabsch)."""
    a = np.array(kb_mm, float) / 1000.0
    # Into the yaw-0 base orientation first (x_kb -> -y, y_kb -> +x), then solve for the rotation.
    a = np.stack([a[:, 1], -a[:, 0]], axis=1)
    b = np.array(base_m, float)
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    h = (a - ca).T @ (b - cb)
    yaw = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    c, s = math.cos(yaw), math.sin(yaw)
    t = cb - np.array([[c, -s], [s, c]]) @ ca
    return float(t[0]), float(t[1]), yaw


def from_reference_presses(keyboard: Keyboard, key_a: Key, tip_a: np.ndarray, key_l: Key, tip_l: np.ndarray,
                           top_z: float) -> KeyFrame:
    """The key frame from the two reference presses, after checking their spacing against the layout."""
    measured = float(np.linalg.norm(np.asarray(tip_l)[:2] - np.asarray(tip_a)[:2]) * 1000)
    expected = float(np.linalg.norm(np.subtract(key_l.center, key_a.center)))
    # A press registers anywhere on its keycap, and the arms' forward kinematics is a few mm off too.
    tolerance = (key_a.size[0] + key_l.size[0]) / 2 + ARM_ERROR_MM
    if abs(measured - expected) > tolerance:
        raise KeyFrameError(
            f"'{key_a.name.upper()}' and '{key_l.name.upper()}' were pressed {measured:.0f} mm apart, but the layout "
            f"'{keyboard.name}' puts them {expected:.0f} mm apart: wrong layout or key pitch for this keyboard")
    frame = KeyFrame(0.0, 0.0, 0.0, top_z)
    frame.add(key_a, tip_a)
    frame.add(key_l, tip_l)
    return frame
