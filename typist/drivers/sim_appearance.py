"""How the simulated scene looks, and what about it the robot cannot know.

Domain randomisation draws a new `Appearance` per scene (lighting, colours, the camera's true mounting,
sensor noise and blur) so that what is learned from simulated frames (the detector, the CAE, the
policies) does not hinge on one exact look, and new `Unknowns` (the table's true height, the joints'
zero offsets). Both are the simulator's truth: the robot computes its camera pose and fingertips from
the nominal kinematics and its encoders, exactly as a real robot with a slightly mis-mounted camera,
an unmeasured table and imperfectly zeroed joints would, and has to measure what matters
(typist.camera_calibration).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import cv2
import numpy as np

CAMERA_JITTER_M = 0.01       # +- per axis, the "about 1 cm"
CAMERA_JITTER_DEG = 1.0      # +- per axis, "about 1 degree"
LIGHT_KEYBOARD_FRACTION = 0.25   # of randomised scenes: a light keyboard on a dark table
TABLE_JITTER_M = 0.02        # +- of the table's true height about the height the robot was set up for
JOINT_OFFSET_DEG = 0.2       # +- per joint: zero offsets that the encoders do not show


@dataclass(frozen=True)
class Appearance:
    light_direction: tuple[float, float, float] = (0.3, 0.2, 1.0)
    light_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.6          # TinyRenderer's defaults
    diffuse: float = 0.35
    specular: float = 0.05
    table_rgba: tuple[float, float, float, float] | None = None     # None: the scene's own colours
    case_rgba: tuple[float, float, float, float] | None = None
    key_rgba: tuple[float, float, float, float] | None = None
    camera_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)    # in the camera's optical frame
    camera_rotation_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # about its x, y, z axes
    noise_sigma: float = 0.0      # grey levels, Gaussian per pixel and channel, new in every frame
    blur_sigma_px: float = 0.0    # Gaussian blur at 640x480 (scaled with the frame size)
    seed: int = 0                 # of the sensor noise's sequence

    @property
    def camera_error(self) -> np.ndarray:
        """4x4: the true optical frame in the nominal one."""
        rx, ry, rz = np.radians(self.camera_rotation_deg)
        cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
        rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        out = np.eye(4)
        out[:3, :3] = rot_z @ rot_y @ rot_x
        out[:3, 3] = self.camera_offset_m
        return out


PLAIN = Appearance()


def _grey_ish(rng: np.random.Generator, lo: float, hi: float, tint: float) -> tuple[float, float, float, float]:
    base = rng.uniform(lo, hi)
    rgb = np.clip(base + rng.uniform(-tint, tint, 3), 0.0, 1.0)
    return (*map(float, rgb), 1.0)


def sample_appearance(rng: np.random.Generator) -> Appearance:
    """A randomised look: most keyboards darker than their table, a quarter of them light on a dark
    table; their shades, the table's colour and the light vary widely. (The light keyboards are drawn
    last, so a dark scene's look is what it was before they were added.)"""
    direction = rng.normal(size=3)
    direction[2] = abs(direction[2]) + 0.8          # light from above
    warmth = rng.uniform(-0.1, 0.1)
    look = Appearance(
        light_direction=tuple(map(float, direction / np.linalg.norm(direction))),
        light_color=(float(1 + warmth), 1.0, float(1 - warmth)),
        ambient=float(rng.uniform(0.4, 0.8)),
        diffuse=float(rng.uniform(0.2, 0.5)),
        specular=float(rng.uniform(0.0, 0.2)),
        table_rgba=_grey_ish(rng, 0.45, 0.9, 0.12),
        case_rgba=_grey_ish(rng, 0.03, 0.2, 0.03),
        key_rgba=_grey_ish(rng, 0.08, 0.3, 0.04),
        camera_offset_m=tuple(map(float, rng.uniform(-CAMERA_JITTER_M, CAMERA_JITTER_M, 3))),
        camera_rotation_deg=tuple(map(float, rng.uniform(-CAMERA_JITTER_DEG, CAMERA_JITTER_DEG, 3))),
        noise_sigma=float(rng.uniform(0.0, 8.0)),
        blur_sigma_px=float(rng.uniform(0.0, 2.0)),
        seed=int(rng.integers(2**31)),
    )
    if rng.uniform() < LIGHT_KEYBOARD_FRACTION:
        look = replace(look, table_rgba=_grey_ish(rng, 0.08, 0.3, 0.06), case_rgba=_grey_ish(rng, 0.65, 0.95, 0.04),
                       key_rgba=_grey_ish(rng, 0.7, 0.97, 0.04))
    return look


@dataclass(frozen=True)
class Unknowns:
    """The scene's physical facts that the robot was not told: where the table top really is against
    the height the robot was set up for, and each joint's zero offset (true angle = encoder + offset)."""
    table_dz_m: float = 0.0
    joint_offsets: tuple[tuple[str, float], ...] = ()      # (joint name, rad)
    # The keyboard up on its feet: its rows rise towards the back at this angle, about its home row (the
    # layout's height is the home row's). Not drawn by a randomised scene (open_sim's `tilt_deg`).
    keyboard_tilt_deg: float = 0.0

    @cached_property
    def offsets(self) -> dict[str, float]:
        return dict(self.joint_offsets)

    def offset(self, joint: str) -> float:
        return self.offsets.get(joint, 0.0)


KNOWN = Unknowns()


def sample_unknowns(rng: np.random.Generator, joints: list[str]) -> Unknowns:
    """A randomised table height and a zero offset for every one of `joints`."""
    dz = float(rng.uniform(-TABLE_JITTER_M, TABLE_JITTER_M))
    offsets = np.radians(rng.uniform(-JOINT_OFFSET_DEG, JOINT_OFFSET_DEG, len(joints)))
    return Unknowns(dz, tuple((name, float(v)) for name, v in zip(joints, offsets)))


def degrade(frame: np.ndarray, appearance: Appearance, rng: np.random.Generator, full_width: int = 640
            ) -> np.ndarray:
    """The camera's blur and noise on a rendered frame (`rng` draws the noise)."""
    out = frame
    sigma = appearance.blur_sigma_px * frame.shape[1] / full_width
    if sigma > 0.15:
        out = cv2.GaussianBlur(out, (0, 0), sigma)
    if appearance.noise_sigma > 0:
        noisy = out.astype(np.float32) + rng.normal(0, appearance.noise_sigma, out.shape).astype(np.float32)
        out = np.clip(noisy, 0, 255).astype(np.uint8)
    return out
