"""The non-learned keyboard detector: one head-camera frame, the layout's case and the robot's own
measurements (camera pose, table height), no ground truth.

A keyboard is the large blob on the table whose colour is not the table's. The table's colour is the
median over the part of the table where a keyboard can lie (the arms' reach, seen through the
camera); every pixel's distance from it (CIE Lab) separates dark keyboards on light tables and light
ones on dark tables alike, with a threshold found in each frame (Otsu), so light and colours do not
matter. The keyboard's pose is then the one whose silhouette fits that blob best: the layout's case
(its footprint on the measured table, up to just below the key tops) projected through the camera,
three unknowns (x, y, yaw) found by a pattern search that minimises the pixels where the silhouette
and the blob disagree. Fitting the whole silhouette, rather than four corners, keeps working when
an edge is blurred, noisy or partly hidden; what it cannot explain tells a wrong layout (its case
has another shape) from a keyboard that is merely partly out of view. A case nearly the table's own
colour leaves only the keys in the blob; where the case cannot explain it, the key field's outline
(the hull of the layout's keys, at their height) is fitted instead, and placed as well.

The outline the camera sees is the case's top at the back and its bottom edge at the front (the front
face is visible from the robot's side); the silhouette is modelled that way.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np

from ..keyboard import Keyboard, keyboard_to_base_xy
from .frames import pixel_to_plane, project

CASE_TOP_BELOW_KEYS_MM = 10.0   # the case top sits about a keycap and a key travel below the key tops
KEYBOARD_AREA_M = ((0.06, 0.65), (-0.45, 0.45))   # base-frame x and y of the table a keyboard can lie on
MIN_AREA_FRACTION = 0.01     # of the image; smaller blobs are not a keyboard
MIN_CONTRAST = 12.0          # Lab units: a keyboard differs from its table by more than this
NOISE_FACTOR = 3.0           # x the table's median contrast: the hysteresis's floor (weak_level)
WINDOW_MARGIN_PX = 24        # around the blob, where the silhouette is compared
MAX_MISMATCH = 0.10          # of the silhouette's area: the right layout fits to about 2-4%
RETRY_MISMATCH = 0.05        # a fit leaving more than this is tried again from a lower threshold
MERGE_PX = 10                # and then with the regions this near joined (a key's gap, 10 mm, is 6-8 px)
MAX_OUT_OF_VIEW = 0.03       # of the silhouette's area allowed outside the frame
FAINT_RATIO = 0.15           # a blob this much smaller than the layout's silhouette is no keyboard of
                             # another shape (by area, a 40% board where a full-size one was said: 0.29)


class DetectionError(RuntimeError):
    """No keyboard could be found in the frame."""


class LayoutMismatch(DetectionError):
    """The keyboard in view does not have the shape of the layout it was said to be."""


@dataclass(frozen=True)
class KeyboardDetection:
    box: tuple[int, int, int, int]      # image bounding box x, y, w, h (px), for Eq. 7 and the ROI mask
    corners_px: np.ndarray              # 4x2: back-left, back-right, front-right, front-left
    x: float                            # case centre on the table, base frame (m)
    y: float
    z: float                            # table plane height, base frame (m)
    yaw: float                          # rad, 0 when the keyboard squarely faces the robot
    size_ratio: float                   # blob / silhouette area: a wrong layout shows here
    mismatch: float = 0.0               # pixels the silhouette does not explain, as a fraction of it

    def to_base(self, xy_mm: np.ndarray, height_mm: float) -> np.ndarray:
        """Keyboard-frame points (mm) at `height_mm` above the table -> base-frame xyz (m)."""
        xy = keyboard_to_base_xy(xy_mm, self.x, self.y, self.yaw)
        return np.column_stack([xy, np.full(len(xy), self.z + height_mm / 1000)])


def eq7_start_points(box: tuple[int, int, int, int]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The paper's Eq. 7 on a detector box (x1, y1 = top-left corner, x2, y2 = width, height, px):
    the 'A' start point (x1 + x2/12, y1 + y2/2) and the 'L' one (x1 + x2/2, y1 + y2/2)."""
    x1, y1, x2, y2 = box
    return (x1 + x2 / 12, y1 + y2 / 2), (x1 + x2 / 2, y1 + y2 / 2)


class _CaseModel:
    """The layout's case on the table as the camera sees it (or, with `field=True`, its key field: the
    keys standing over a case the camera cannot tell from the table)."""

    def __init__(self, keyboard: Keyboard, k: np.ndarray, camera_pose: np.ndarray, table_z: float,
                 field: bool = False):
        hx, hy = np.array(keyboard.case_size, float) / 2
        self.k, self.pose, self.table_z = k, camera_pose, table_z
        self.top = table_z + (keyboard.height_mm - CASE_TOP_BELOW_KEYS_MM) / 1000
        self.footprint = np.array([(-hx, hy), (hx, hy), (hx, -hy), (-hx, -hy)])     # keyboard frame, mm
        self.low, self.high = table_z, self.top
        if field:           # every key's corners, at the keys' height over the case top
            pts = np.array(keyboard.key_corners(), np.float32)
            self.footprint = cv2.convexHull(pts).reshape(-1, 2).astype(float)
            self.low, self.high = self.top, keyboard.key_tops_z(table_z)

    def corners(self, p: np.ndarray) -> np.ndarray:
        """The footprint's base-frame corners at its bottom then at its top, at pose (x, y, yaw)."""
        xy = keyboard_to_base_xy(self.footprint, p[0], p[1], p[2])
        n = len(xy)
        return np.vstack([np.column_stack([xy, np.full(n, self.low)]), np.column_stack([xy, np.full(n, self.high)])])

    def silhouette(self, p: np.ndarray) -> np.ndarray:
        """The image polygon (hull of the projected corners, px)."""
        uv = project(self.corners(p), self.pose, self.k)
        return cv2.convexHull(uv.astype(np.float32)).reshape(-1, 2)

    def outline(self, p: np.ndarray) -> np.ndarray:
        """Back-left, back-right (case top), front-right, front-left (case bottom) in the image."""
        c = self.corners(p)
        return project(np.array([c[4], c[5], c[2], c[3]]), self.pose, self.k)


def _raster(poly: np.ndarray, shape: tuple[int, int], origin: np.ndarray) -> np.ndarray:
    """A polygon (px) drawn anti-aliased into a float image of `shape` whose (0, 0) is `origin`."""
    shift = 4
    pts = np.round((poly - origin) * (1 << shift)).astype(np.int32)
    img = np.zeros(shape, np.uint8)
    cv2.fillPoly(img, [pts], 255, lineType=cv2.LINE_AA, shift=shift)
    return img.astype(np.float32) / 255.0


def _area_mask(shape: tuple[int, int], k: np.ndarray, camera_pose: np.ndarray, table_z: float) -> np.ndarray:
    """The pixels showing the part of the table a keyboard can lie on."""
    (x0, x1), (y0, y1) = KEYBOARD_AREA_M
    border = [(x, y0) for x in np.linspace(x0, x1, 12)] + [(x1, y) for y in np.linspace(y0, y1, 12)] + \
             [(x, y1) for x in np.linspace(x1, x0, 12)] + [(x0, y) for y in np.linspace(y1, y0, 12)]
    pts = np.array([[x, y, table_z] for x, y in border])
    cam = (np.linalg.inv(camera_pose)[:3] @ np.column_stack([pts, np.ones(len(pts))]).T).T
    pts = pts[cam[:, 2] > 0.05]          # only what lies in front of the camera
    mask = np.zeros(shape, np.uint8)
    if len(pts) >= 3:
        uv = np.clip(project(pts, camera_pose, k), -4 * shape[1], 4 * shape[1])
        cv2.fillPoly(mask, [cv2.convexHull(uv.astype(np.int32))], 1)
    return mask.astype(bool)


def contrast_map(frame: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Each pixel's colour distance (CIE Lab) from the table's colour, the median over `area`."""
    lab = cv2.cvtColor(cv2.GaussianBlur(frame, (0, 0), 1.0), cv2.COLOR_RGB2LAB).astype(np.float32)
    table = np.median(lab[area], axis=0)
    return np.linalg.norm(lab - table, axis=2)


def weak_level(dist: np.ndarray, area: np.ndarray, level: float) -> float:
    """The hysteresis's lower threshold on a quiet table: under half the contrast, down to NOISE_FACTOR
    times the table's median contrast (its noise). A light grey case rim on a beige table lies at 4-11
    Lab units against the noise's median of 2.2; half of that scene's threshold, 10.9, cut off the
    case's front and left and the layout was refused."""
    quiet = dist[area & (dist < level)]
    noise = float(np.median(quiet)) if quiet.size else level
    return float(np.clip(NOISE_FACTOR * noise, MIN_CONTRAST / 2, level / 2))


@dataclass
class _Contrast:
    """What every attempt at the keyboard's blob shares: each pixel's contrast with the table, the
    threshold and the pixels over it (closed, then opened)."""
    dist: np.ndarray
    area: np.ndarray
    level: float
    strong: np.ndarray


def _contrast(frame: np.ndarray, area: np.ndarray) -> _Contrast:
    if area.sum() < MIN_AREA_FRACTION * area.size:
        raise DetectionError("no keyboard in view (the camera does not see the table)")
    dist = contrast_map(frame, area)
    scaled = np.clip(dist * 2, 0, 255).astype(np.uint8)
    level, _ = cv2.threshold(scaled[area].reshape(-1, 1), 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    # Half of Otsu's split: the table's own noise stays below it, keys that are nearly the table's colour do not.
    level = max(level / 4, MIN_CONTRAST)
    strong = ((dist > level) & area).astype(np.uint8)
    strong = cv2.morphologyEx(strong, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    strong = cv2.morphologyEx(strong, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    if not strong.any():
        raise DetectionError("no keyboard in view (nothing on the table differs from it)")
    return _Contrast(dist, area, float(level), strong)


def _blob(c: _Contrast, hint: np.ndarray | None, low: float, merge_px: int = 0) -> np.ndarray:
    """The keyboard's region: what the pixels over the threshold seed down to `low`, inside the area, the
    biggest one (or, with `hint`, the one that covers most of the hint's pixels), filled. With
    `merge_px`, the regions within that distance of it join it, and the blob is their hull."""
    # Hysteresis, as an edge detector's: what is less unlike the table and touches the blob is keyboard
    # too (a black keyboard on a black table, its far end in less light, came out a third short; dark
    # keys under a light row that set the threshold left the row alone, smaller than the table's edge).
    weak = ((c.dist > low) & c.area).astype(np.uint8)
    weak = cv2.morphologyEx(weak, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(weak | c.strong, connectivity=8)
    seeded = np.zeros(count, bool)          # the regions that hold pixels over the threshold
    seeded[np.unique(labels[c.strong > 0])] = True
    seeded[0] = False
    hinted = labels[hint & seeded[labels]] if hint is not None else np.zeros(0, int)
    if len(hinted):
        best = int(np.argmax(np.bincount(hinted, minlength=count)))
    else:
        best = int(np.argmax(np.where(seeded, stats[:, cv2.CC_STAT_AREA], -1)))
    if stats[best, cv2.CC_STAT_AREA] < MIN_AREA_FRACTION * c.area.size:
        raise DetectionError("no keyboard in view (the largest thing on the table is too small)")
    region = labels == best
    solid = np.zeros_like(c.strong)
    if merge_px:
        # Rows of keys apart on a case the table's colour (dark keys on a near-black case on a black
        # table: the F-row stood alone, the rest was the blob, and neither the case nor the field fitted).
        near = cv2.dilate(region.astype(np.uint8), np.ones((2 * merge_px + 1,) * 2, np.uint8)).astype(bool)
        region = np.isin(labels, np.unique(labels[near & seeded[labels]]))
        ys, xs = np.nonzero(region)
        cv2.fillConvexPoly(solid, cv2.convexHull(np.column_stack([xs, ys]).astype(np.int32)), 1)
        return solid.astype(bool)
    # A keyboard is solid: what its outline encloses is keyboard, even keys nearly the table's colour
    # (light keys on a light table leave only the case's rim above the threshold).
    contours, _ = cv2.findContours(region.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(solid, contours, -1, 1, thickness=cv2.FILLED)
    return solid.astype(bool)


def _pattern_search(cost, p0: np.ndarray, steps: np.ndarray, min_steps: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimise `cost` from `p0` by compass search: try +-step on each axis, halve the steps when none helps."""
    p, best = p0.copy(), cost(p0)
    steps = steps.copy()
    while (steps > min_steps).any():
        improved = False
        for i in range(len(p)):
            for sign in (1, -1):
                q = p.copy()
                q[i] += sign * steps[i]
                c = cost(q)
                if c < best:
                    p, best, improved = q, c, True
                    break
        if not improved:
            steps = steps / 2
    return p, best


class _Fit(NamedTuple):
    pose: np.ndarray        # x, y, yaw
    mismatch: float         # the fraction of the silhouette unexplained
    sil_area: float         # px
    inside: float           # px of the silhouette inside the frame
    blob: np.ndarray


def _fit_blob(blob: np.ndarray, c: _Contrast, low: float, keyboard: Keyboard, intrinsics: np.ndarray,
              camera_pose: np.ndarray, table_z: float) -> _Fit:
    """The case's pose fitted to `blob` (grown down to `low`), or, where the case cannot explain it, the
    key field's."""
    h, w = blob.shape
    ys, xs = np.nonzero(blob)
    x0, y0 = max(xs.min() - WINDOW_MARGIN_PX, 0), max(ys.min() - WINDOW_MARGIN_PX, 0)
    x1, y1 = min(xs.max() + WINDOW_MARGIN_PX + 1, w), min(ys.max() + WINDOW_MARGIN_PX + 1, h)
    origin = np.array([x0, y0], float)
    # Soft blob: the contrast ramps from the table's (0) to the keyboard's (1) over the threshold, so an
    # edge's blurred pixels say where between two pixels it lies.
    inner = np.median(c.dist[blob])
    window = c.dist[y0:y1, x0:x1]
    target = np.clip((window - low) / max(inner - low, 1e-6), 0.0, 1.0)
    target[~(blob[y0:y1, x0:x1] | (window <= c.level))] = 0.0      # other things unlike the table: not the keyboard
    core = cv2.erode(blob[y0:y1, x0:x1].astype(np.uint8), np.ones((3, 3), np.uint8), iterations=2).astype(bool)
    target[core] = 1.0                  # keys and case alike, whatever their own contrast
    case = _CaseModel(keyboard, intrinsics, camera_pose, table_z)
    fit = _fit(case, target, origin, xs, ys, (w, h))
    if fit[1] > MAX_MISMATCH:
        # A case nearly the table's colour leaves only its keys in the blob: fit the key field, and take
        # it where it explains the blob as the case should (a wrong layout's field does not).
        field = _CaseModel(keyboard, intrinsics, camera_pose, table_z, field=True)
        field_fit = _fit(field, target, origin, xs, ys, (w, h))
        if field_fit[1] <= MAX_MISMATCH:
            fit = field_fit
    return _Fit(*fit, blob)


def detect_keyboard(frame: np.ndarray, keyboard: Keyboard, intrinsics: np.ndarray, camera_pose: np.ndarray,
                    table_z: float, region: tuple[float, float, float, float] | None = None) -> KeyboardDetection:
    """The keyboard's pose in the base frame from one RGB frame, the camera's intrinsics and pose (the
    robot's, calibrated) and the table's height; `region` (a px box, e.g. from the learned detector)
    says which of the things on the table is the keyboard."""
    h, w = frame.shape[:2]
    area = _area_mask((h, w), intrinsics, camera_pose, table_z)
    hint = None
    if region is not None:      # a hint of which blob is the keyboard, not a crop: a box may cut its end off
        x1, y1, x2, y2 = region
        hint = np.zeros_like(area)
        hint[max(int(y1), 0):min(int(y2), h), max(int(x1), 0):min(int(x2), w)] = True
    # The blob as the hysteresis grows it from half the contrast; where the fit leaves more unexplained
    # than the right layout does (RETRY_MISMATCH), once more from the table's noise (a case rim nearly
    # the table's colour), and where still no fit explains it, with the regions within a key's gap
    # joined (rows apart on a case the table's colour); the best fit is taken.
    c = _contrast(frame, area)
    fits = [_fit_blob(_blob(c, hint, c.level / 2), c, c.level / 2, keyboard, intrinsics, camera_pose, table_z)]
    quiet = None                            # (its median is taken only where the first fit needs it)
    for merge, enough in ((0, RETRY_MISMATCH), (MERGE_PX, MAX_MISMATCH)):     # (joined: only where none fits)
        if min(fit.mismatch for fit in fits) <= enough:
            break
        quiet = weak_level(c.dist, area, c.level) if quiet is None else quiet
        if not merge and quiet >= c.level / 2:
            continue                        # a loud table: the same threshold, the same blob
        try:
            blob = _blob(c, hint, quiet, merge)
        except DetectionError:
            continue
        fits.append(_fit_blob(blob, c, quiet, keyboard, intrinsics, camera_pose, table_z))
    p, mismatch, sil_area, inside, blob = min(fits, key=lambda fit: fit.mismatch)
    case = _CaseModel(keyboard, intrinsics, camera_pose, table_z)
    if inside < (1 - MAX_OUT_OF_VIEW) * sil_area:
        raise DetectionError("the keyboard is partly out of the camera's view")
    if mismatch > MAX_MISMATCH and blob.sum() < FAINT_RATIO * sil_area:
        # Not a keyboard of another shape: nothing a keyboard's size stands out from the table at all.
        raise DetectionError(f"no keyboard in view stands out from the table: the largest thing unlike it "
                             f"is {blob.sum() / max(sil_area, 1.0):.0%} of what '{keyboard.name}' would "
                             "cover (a keyboard the table's colour, or too little light?)")
    if mismatch > MAX_MISMATCH:
        # A case of another size or proportion cannot be fitted to the blob: a wrong layout, not a pose.
        raise LayoutMismatch(f"the keyboard in view does not have the shape of '{keyboard.name}' "
                             f"({keyboard.case_size[0]:g} x {keyboard.case_size[1]:g} mm; {mismatch:.0%} of its "
                             f"outline unexplained): wrong keyboard layout?")
    sil = case.silhouette(p)
    bx, by, bw, bh = cv2.boundingRect(np.round(sil).astype(np.int32))
    return KeyboardDetection((bx, by, bw, bh), case.outline(p), float(p[0]), float(p[1]), float(table_z),
                             float(p[2]), float(blob.sum() / max(sil_area, 1.0)), float(mismatch))


def _fit(model: _CaseModel, target: np.ndarray, origin: np.ndarray, xs: np.ndarray, ys: np.ndarray,
         frame_size: tuple[int, int]) -> tuple[np.ndarray, float, float, float]:
    """The pose (x, y, yaw) whose silhouette of `model` best matches `target`; with the fraction of the
    silhouette it leaves unexplained, the silhouette's area and how much of it lies in the frame (px)."""
    def cost(p):
        # Over the whole image: the window's mismatch, and all of the silhouette that falls outside the
        # window (no blob there). Without the second term a silhouette put mostly off the window cost
        # almost nothing: on a black table whose black keyboard stayed under the threshold, one laid
        # over a sliver of the robot's body passed with "9.5% unexplained", 115 mm from the keyboard.
        sil = model.silhouette(p)
        inside = _raster(sil, target.shape, origin)
        outside = max(abs(float(cv2.contourArea(sil.astype(np.float32)))) - float(inside.sum()), 0.0)
        return float(np.abs(inside - target).sum()) + outside

    centre = pixel_to_plane([[xs.mean(), ys.mean()]], model.pose, model.k, model.top)[0]
    start = min((np.array([centre[0], centre[1], math.radians(a)]) for a in range(-15, 16, 5)), key=cost)
    p, best = _pattern_search(cost, start, np.array([0.01, 0.01, math.radians(2.0)]),
                              np.array([2e-4, 2e-4, math.radians(0.02)]))
    sil = model.silhouette(p)
    sil_area = float(cv2.contourArea(sil.astype(np.float32)))
    w, h = frame_size
    inside = float(cv2.contourArea(cv2.intersectConvexConvex(
        sil.astype(np.float32), np.array([[0, 0], [w, 0], [w, h], [0, h]], np.float32))[1])) \
        if sil_area > 0 else 0.0
    return p, best / max(sil_area, 1.0), sil_area, inside
