"""Keyboards read from keyboard-layout-editor (KLE) files: keys, legends, geometry in mm, char -> key.

A keyboard file is KLE's downloaded JSON: an array whose optional first element is a metadata object and
whose other elements are rows (lists of legend strings and property objects that apply to the next key).
The geometry follows KLE itself: ``x``/``y`` move the cursor, ``w``/``h`` size the next key, ``x2``/``y2``/
``w2``/``h2`` give it a second rectangle (ISO Enter), ``r`` rotates keys (degrees, clockwise on screen) about
(``rx``, ``ry``); setting ``rx`` or ``ry`` moves the cursor to (rx, ry), and rotation persists until changed.
``c`` is the keycap colour (``#rgb`` or ``#rrggbb``; it applies to the keys that follow until changed, as in
KLE) and the metadata's ``backcolor`` the case's: the simulator paints them. ``a`` (alignment) places each
line of a legend on the keycap (below); ``d`` makes the next item a decal, a label printed on the case and
no key. Other properties (``f``, ``t``, ...) only style KLE's drawing and are ignored.

Metadata keys read by typist (all optional; unknown keys such as KLE's ``author`` are ignored):

===================  ============================================================  ==========================
``name``             display name                                                  the file name's stem
``pitch_mm``         key pitch, a number or ``[x, y]``                             19.05
``case_mm``          outer case ``[width, depth]``                                 key field + 12 mm a side
``travel_mm``        total key travel                                              4.0
``actuation_mm``     travel at which a key registers                               2.0 (half a
                                                                                   shallower travel)
``keycap_mm``        top side of a 1u keycap                                       0.66 x pitch x
``field_offset_mm``  typist extension: ``[x, y]`` of the key field's bounding-box  [0, 0]
                     centre from the case centre, keyboard frame (palm rest ->
                     positive y)
``height_mm``        typist extension: height of the key tops above the table      25.0
``hysteresis_mm``    typist extension: a pressed key releases this far above the   0.5 (half a
                     actuation point (must be below ``actuation_mm``)              lower actuation)
===================  ============================================================  ==========================

Keyboard frame: millimetres, origin at the case centre, x to the right along the rows as the typist sees
them, y toward the back (the function row has larger y than the space bar), z up; angles counter-clockwise
seen from above. KLE's y grows downward, so it is flipped, and KLE's clockwise ``r`` becomes ``-r``.

Characters, from the legends in the keycap's left and centre columns (the right column's, AltGr's, and
the front face's, a keypad or Fn layer's, are not typed, unless they are all the key has: Apple's
right-aligned names, a stealth keycap's front legends; KLE's HTML is read as text): a
single-letter legend types the lower-case letter, and the upper-case one with Shift; a legend on the top
row and one on the bottom ("!\\n1") type the bottom one, and the top one with Shift, each only when it is a
single printable ASCII character (so "£\\n3" still types '3'; a keypad's "7\\nHome" types '7', as with Num
Lock on); any other single printable character legend ("5", "/") types itself. ``Space`` or an unlabelled
key at least 2u wide with no key below it types ' ', ``Enter``/``Return`` '\\n', ``Tab`` '\\t'; other
legends name keys that type nothing. Named keys are also read by their keycap symbols ('⇧', '⏎'), alone
or beside the name, with a side ("Left Shift") or an arrow ("← Backspace") beside it (`_key_name`). A
letter under a legend typist does not type ('∧' over 'Q') is a letter key. Where no key is named
Backspace, the one named Rub Out, Inst Del, Delete or Del (Apple's and Commodore's name for it) is.
Keys square to each other that reach slightly into each other (less than a quarter of the smaller one;
KLE draws keys inset) meet halfway; deeper overlaps are refused.
"""

from __future__ import annotations

import html
import json
import math
import re
import string
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

BUILTIN_NAMES: tuple[str, ...] = ("A", "B", "C", "D", "E", "laptop-a", "laptop-b")
BUILTIN_DIR = Path(__file__).with_name("keyboards")
TEXT_CHARS = "".join(map(chr, range(32, 127))) + "\n\t"
"""The characters typist can be asked to type: printable ASCII, newline and tab."""

_DEFAULT_PITCH_MM = 19.05
_CASE_MARGIN_MM = 12.0
_ROW_PROPS = ("x", "y", "w", "h", "x2", "y2", "w2", "h2", "r", "rx", "ry")
_SIZE_PROPS = ("w", "h", "w2", "h2")
_KEY_RESET = (1.0, 1.0, 0.0, 0.0, None, None)  # w, h, x2, y2, w2, h2 after each key (w2/h2 None: as w/h)
_ALIASES = {"return": "enter", "escape": "esc", "control": "ctrl", "bksp": "backspace",
            "back space": "backspace", "spacebar": "space", "capslock": "caps lock", "caps": "caps lock"}
_NAMED_CHARS = {"space": " ", "enter": "\n", "tab": "\t"}
# Keycap symbols for the named keys, alone ("⇧") or beside the name ("⇧ Shift", "Enter ⏎"); the
# arrows a layout also uses for arrow keys ('←') are not among them, though beside a name ("← Backspace")
# they are decoration too.
_NAME_SYMBOLS = {"⇧": "shift", "⇪": "caps lock", "⏎": "enter", "↵": "enter", "↩": "enter", "⌤": "enter",
                 "⇥": "tab", "↹": "tab", "⌫": "backspace", "␣": "space"}
# KLE's own icon font draws these keys' symbols: <i class='kb kb-Return-2'></i> is a '⏎'.
_KLE_ICONS = ((re.compile(r"<i\s+class=['\"]kb kb-(?:Return|Unicode-Enter)-\d['\"]\s*>\s*</i>", re.I), "⏎"),
              (re.compile(r"<i\s+class=['\"]kb kb-Tab-\d['\"]\s*>\s*</i>", re.I), "⇥"),
              (re.compile(r"<i\s+class=['\"]kb kb-Unicode-BackSpace-DeleteLeft-\w+['\"]\s*>\s*</i>", re.I), "⌫"))
_SIDES = ("left ", "right ", "l ", "r ", "l-", "r-", "l", "r")       # "Left Shift", "RShift"
# The keys typist knows by name (what `Keyboard.named` finds); a key with two legends that are names
# (Apple's "enter" over "return") is the one typist knows.
NAMED_KEYS = ("space", "enter", "tab", "backspace", "shift", "caps lock")
_BACKSPACE_ELSEWHERE = ("rub out", "inst del", "delete", "del")     # its name where a layout has no Backspace
# KLE's legend places, in the order its format numbers them: rows top, centre, bottom (each left, centre,
# right), then the front face. A legend's n-th line goes to place _LABEL_PLACES[a][n] for the alignment `a`
# (KLE's property, default 4, kept from key to key), or nowhere (-1). A format fact of KLE's serialisation.
_LABEL_PLACES = (
    (0, 6, 2, 8, 9, 11, 3, 5, 1, 4, 7, 10),
    (1, 7, -1, -1, 9, 11, 4, -1, -1, -1, -1, 10),
    (3, -1, 5, -1, 9, 11, -1, -1, 4, -1, -1, 10),
    (4, -1, -1, -1, 9, 11, -1, -1, -1, -1, -1, 10),
    (0, 6, 2, 8, 10, -1, 3, 5, 1, 4, 7, -1),
    (1, 7, -1, -1, 10, -1, 4, -1, -1, -1, -1, -1),
    (3, -1, 5, -1, 10, -1, -1, -1, 4, -1, -1, -1),
    (4, -1, -1, -1, 10, -1, -1, -1, -1, -1, -1, -1),
)

Point = tuple[float, float]


class KeyboardError(ValueError):
    """A keyboard file or request that typist cannot use; the message is one user-readable line."""


@dataclass(frozen=True)
class Key:
    """One key; ``index`` (its order in the file) is its identity, since names may repeat."""

    index: int
    legend: str
    name: str
    center: Point
    size: Point
    angle_deg: float
    unshifted: str | None
    shifted: str | None
    secondary: tuple[Point, Point] | None = None
    """(centre, size) of KLE's second rectangle (ISO Enter, stepped keys), rotated like the key."""
    color: tuple[float, float, float, float] | None = None
    """The keycap's colour (RGBA, 0-1) from KLE's ``c``; None where the file gives none."""
    labels: tuple[str, ...] = ()
    """The legend's labels by place on the keycap (_LABEL_PLACES), as KLE's ``a`` (alignment) puts them."""

    @property
    def is_letter(self) -> bool:
        """Whether Caps Lock changes what this key types: a letter, its capital on the shifted layer."""
        u = self.unshifted
        return u is not None and len(u) == 1 and u.isalpha() and self.shifted == u.upper() != u

    def rects(self) -> list[tuple[Point, Point]]:
        """The key's rectangles as (centre, size), all turned by ``angle_deg`` about their own centres."""
        return [(self.center, self.size)] + ([self.secondary] if self.secondary else [])


@dataclass(frozen=True)
class Keyboard:
    """A parsed, checked keyboard; lengths in mm, positions in the keyboard frame (see the module doc)."""

    name: str
    keys: tuple[Key, ...]
    pitch: Point
    case_size: Point
    travel_mm: float
    actuation_mm: float
    hysteresis_mm: float
    keycap_mm: float
    height_mm: float
    source: str
    case_color: tuple[float, float, float, float] | None = None
    """The case's colour (RGBA, 0-1) from the metadata's ``backcolor``; None where the file gives none."""

    def key_tops_z(self, table_z: float) -> float:
        """Height (m) of the key tops of a flat keyboard standing on a table at `table_z` (m), in the same
        frame: the layout's ``height_mm`` over the table."""
        return table_z + self.height_mm / 1000

    @property
    def field_bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in mm over every key rectangle, rotation included."""
        return _bounds(self.keys)

    def key_corners(self) -> list[Point]:
        """Every corner of every key's rectangles, rotation included (mm, keyboard frame)."""
        return _key_corners(self.keys)

    @property
    def middle_x(self) -> float:
        """x of the middle of the key field, where the keyboard is split between the two arms."""
        xmin, _, xmax, _ = self.field_bounds
        return (xmin + xmax) / 2

    @cached_property
    def _block_center(self) -> Point:
        """Centre of the letter keys: "main" keys are the ones nearest to it (main '1' over numpad '1')."""
        letters = [k.center for k in self.keys if len(k.name) == 1 and k.name in string.ascii_lowercase]
        if not letters:
            xmin, ymin, xmax, ymax = self.field_bounds
            return ((xmin + xmax) / 2, (ymin + ymax) / 2)
        xs, ys = zip(*letters)
        return ((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2)

    def main_distance(self, key: Key) -> float:
        """How far `key` lies from the letter block: of two keys that type the same, the nearer is the
        main block's (the main row's '1', not the keypad's)."""
        return math.dist(key.center, self._block_center)

    @cached_property
    def _char_map(self) -> dict[str, tuple[Key, bool]]:
        """Best key per character: unshifted beats shifted, then nearness to the letter block."""
        best: dict[str, tuple[Key, bool]] = {}
        for key in self.keys:
            for ch, shift in ((key.unshifted, False), (key.shifted, True)):
                if ch is None:
                    continue
                old = best.get(ch)
                if old is None or (shift, self.main_distance(key)) < (old[1], self.main_distance(old[0])):
                    best[ch] = (key, shift)
        return best

    def key_for_char(self, ch: str) -> tuple[Key, bool]:
        """(key, needs_shift) that types ``ch``."""
        try:
            return self._char_map[ch]
        except KeyError:
            raise KeyboardError(f"{self.name} cannot type {ch!r}") from None

    def keys_for_char(self, ch: str) -> list[tuple[Key, bool]]:
        """Every (key, needs_shift) that types ``ch``, the best first (as `key_for_char`)."""
        return self._char_ways.get(ch, [])

    @cached_property
    def _char_ways(self) -> dict[str, list[tuple[Key, bool]]]:
        ways: dict[str, list[tuple[Key, bool]]] = {}
        for key in self.keys:
            for ch, shift in ((key.unshifted, False), (key.shifted, True)):
                if ch is not None:
                    ways.setdefault(ch, []).append((key, shift))
        return {ch: sorted(w, key=lambda kw: (kw[1], self.main_distance(kw[0]))) for ch, w in ways.items()}

    def unsupported_chars(self, text: str) -> list[str]:
        """Distinct characters of ``text`` this keyboard cannot type, in order of first appearance."""
        return [ch for ch in dict.fromkeys(text) if ch not in self._char_map]

    def named(self, name: str) -> list[Key]:
        """All keys with this canonical name, left to right."""
        return sorted((k for k in self.keys if k.name == name.lower()), key=lambda k: k.center[0])

    def find(self, name: str) -> Key:
        """The main key of that name: the one nearest the letter block (main Enter, not the numpad's)."""
        keys = self.named(name)
        if not keys:
            raise KeyboardError(f"{self.name} has no {name!r} key")
        return min(keys, key=self.main_distance)


def reference_keys(kb: Keyboard) -> tuple[Key, Key]:
    """The 'a' and 'l' keys, which calibration presses with the left and right arm."""
    for name in ("a", "l"):
        if not kb.named(name):
            raise KeyboardError(f"{kb.name} has no {name.upper()!r} key, needed for calibration")
        if len(kb.named(name)) > 1:
            raise KeyboardError(f"{kb.name} has {len(kb.named(name))} {name.upper()!r} keys: calibration needs "
                                "exactly one (the key frame is fixed by which key registered)")
    return kb.find("a"), kb.find("l")


# How far from the middle of 'A'-'L' the arms are known to reach every key (tests/test_reach.py checks
# every built-in key, up to 310 mm to the side and 67 mm ahead or behind, at the corners of the poses).
REACH_SIDEWAYS_MM = 320.0
REACH_DEPTH_MM = 90.0


def _reach_offsets(kb: Keyboard) -> np.ndarray:
    """Every key's distance (mm) to the side and ahead/behind of the home row's middle (between 'A'
    and 'L'), in the order of `kb.keys`."""
    a, l = reference_keys(kb)
    mid = (np.array(a.center) + np.array(l.center)) / 2
    return np.abs(np.array([k.center for k in kb.keys], float) - mid)


def beyond_reach(kb: Keyboard) -> frozenset[int]:
    """The keys further from the home row's middle than the arms' tested reach (a wide keyboard's
    numpad): typing leaves them out (typewriter.plan_strokes), and a text that needs one is refused."""
    far = (_reach_offsets(kb) > (REACH_SIDEWAYS_MM, REACH_DEPTH_MM)).any(axis=1)
    return frozenset(k.index for k, out in zip(kb.keys, far) if out)


def reach_problem(kb: Keyboard, key: Key) -> str:
    """Why `key` is beyond the arms' reach, in words."""
    dx, dy = _reach_offsets(kb)[kb.keys.index(key)]
    return (f"key {key.name!r} lies {dx:.0f} mm to the side and {dy:.0f} mm ahead/behind of the home row's "
            f"middle; the arms reach keys up to {REACH_SIDEWAYS_MM:g} mm to the side and {REACH_DEPTH_MM:g} mm "
            "ahead or behind")


def check_reach(kb: Keyboard) -> None:
    """Refuse a keyboard whose keys every run needs ('A', 'L', Backspace) lie beyond the arms' tested
    reach (before anything moves); other keys beyond it are only left out of typing."""
    far = beyond_reach(kb)
    needed = [*reference_keys(kb), *kb.named("backspace")[:1]]
    for key in needed:
        if key.index in far:
            raise KeyboardError(f"{kb.name}: {reach_problem(kb, key)}")


def keyboard_to_base_xy(xy_mm, x: float, y: float, yaw: float) -> np.ndarray:
    """Keyboard-frame points (mm; x right, y to the back) -> base-frame xy (m), for a keyboard whose
    frame origin lies at base-frame (x, y) m, turned by `yaw` rad. At yaw 0 the keyboard's right is the
    robot's -y and its back the robot's +x. The simulator's truth, the camera's estimate and the fitted
    key frame all place a keyboard this way."""
    pts = np.atleast_2d(np.asarray(xy_mm, float)) / 1000.0
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([pts[:, 1] * c + pts[:, 0] * s + x, pts[:, 1] * s - pts[:, 0] * c + y], axis=1)


def load_keyboard(path: str | Path) -> Keyboard:
    """Read and check a KLE file; every problem raises KeyboardError."""
    return _load(Path(path), str(path))


def builtin_keyboard(name: str) -> Keyboard:
    """One of BUILTIN_NAMES (case-insensitive), read from typist/keyboards/."""
    for builtin in BUILTIN_NAMES:
        if builtin.lower() == name.lower():
            return _load(BUILTIN_DIR / f"{builtin}.json", f"builtin:{builtin}")
    raise KeyboardError(f"unknown keyboard {name!r}; built-in keyboards: {', '.join(BUILTIN_NAMES)}")


MAX_FILE_BYTES = 2_000_000     # KLE presets are a few kB to 100 kB
MAX_KEYS = 500


def _load(path: Path, source: str) -> Keyboard:
    try:
        if path.is_file() and path.stat().st_size > MAX_FILE_BYTES:
            raise KeyboardError(f"{source}: the keyboard file is {path.stat().st_size / 1e6:.1f} MB; a keyboard "
                                f"layout is at most {MAX_FILE_BYTES / 1e6:g} MB")
        text = path.read_text(encoding="utf-8-sig")     # a BOM, as Windows editors save it, is no JSON error
    except FileNotFoundError:
        raise KeyboardError(f"keyboard file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or err
        raise KeyboardError(f"{source}: cannot read keyboard file ({reason})") from None
    try:
        data = _parse_layout(text)
    except json.JSONDecodeError as err:
        where = f"line {err.lineno}, column {err.colno}"
        raise KeyboardError(f"{source}: malformed JSON at {where}: {err.msg}") from None
    except RecursionError:
        raise KeyboardError(f"{source}: the JSON is nested too deeply to be a keyboard layout") from None
    return _build(data, source, path.stem)


_JSON_STRING = re.compile(r'("(?:[^"\\]|\\.)*")')
_BARE_KEY = re.compile(r"([{,]\s*)([A-Za-z_$][\w$]*)(\s*:)")


def _parse_layout(text: str) -> Any:
    """A layout file's JSON, or what KLE's "Raw data" box shows (and its upload reads): the same rows
    without the outer brackets, property names unquoted (`{w:1.5},"Tab"`). A file that is neither
    raises the JSON error of reading it as JSON."""
    try:
        data = json.loads(text)
        if not (isinstance(data, list) and any(isinstance(item, str) for item in data)
                and not any(isinstance(item, list) for item in data)):
            return data
    except json.JSONDecodeError as err:
        strict_error = err
    else:
        strict_error = None                  # one row's keys alone (`["Q","W"]`): raw data's single row
    parts = _JSON_STRING.split(text)         # the strings at odd places: names inside them stay as they are
    quoted = "".join(part if i % 2 else _BARE_KEY.sub(r'\1"\2"\3', part) for i, part in enumerate(parts))
    try:
        return json.loads(f"[{quoted}]")
    except json.JSONDecodeError:
        if strict_error is None:
            return data
        raise strict_error from None


def _build(data: Any, source: str, default_name: str) -> Keyboard:
    """Keyboard from parsed JSON: metadata, KLE layout, then placement of the field in the case."""
    if not isinstance(data, list):
        raise KeyboardError(f"{source}: a KLE file is a JSON array of rows, not {type(data).__name__}")
    meta, rows = ({}, data) if not data or not isinstance(data[0], dict) else (data[0], data[1:])
    m = _Meta(meta, source)
    name = meta.get("name", default_name)
    if not isinstance(name, str):
        raise KeyboardError(f"{source}: metadata 'name' must be a string, not {name!r}")
    pitch = m.pair("pitch_mm", (_DEFAULT_PITCH_MM,) * 2, positive=True, scalar=True)
    travel = m.number("travel_mm", 4.0)
    # Unset, actuation and hysteresis follow a shallow key's travel (travel_mm 1.5 alone was refused
    # for the default actuation, 2 mm; actuation_mm 0.4 for the default hysteresis).
    actuation = m.number("actuation_mm", min(2.0, travel / 2))
    hysteresis = m.number("hysteresis_mm", min(0.5, actuation / 2))
    keycap = m.number("keycap_mm", 0.66 * pitch[0])
    height = m.number("height_mm", 25.0)
    offset = m.pair("field_offset_mm", (0.0, 0.0), positive=False)
    if actuation >= travel:
        raise KeyboardError(f"{source}: actuation_mm ({actuation}) must be less than travel_mm ({travel})")
    if keycap > min(pitch):
        raise KeyboardError(f"{source}: keycap_mm ({keycap}) is larger than the key pitch")
    if hysteresis >= actuation:
        raise KeyboardError(f"{source}: hysteresis_mm ({hysteresis}) must be less than actuation_mm "
                            f"({actuation})")

    case_color = None
    if "backcolor" in meta:
        case_color = _colour(meta["backcolor"], f"{source}: metadata 'backcolor'")
    keys = _layout(rows, pitch, source)
    if len(keys) > MAX_KEYS:
        raise KeyboardError(f"{source}: {len(keys)} keys; a keyboard has at most {MAX_KEYS}")
    keys = _trim_slight_overlaps(keys)
    _check_overlaps(keys, source)
    xmin, ymin, xmax, ymax = _bounds(keys)
    field = (xmax - xmin, ymax - ymin)
    case = m.pair("case_mm", (field[0] + 2 * _CASE_MARGIN_MM, field[1] + 2 * _CASE_MARGIN_MM), positive=True)
    for i in (0, 1):
        if abs(offset[i]) + field[i] / 2 > case[i] / 2 + 1e-6:
            raise KeyboardError(f"{source}: case {case[0]:g} x {case[1]:g} mm is smaller than the key field "
                                f"({field[0]:.1f} x {field[1]:.1f} mm) at offset "
                                f"({offset[0]:g}, {offset[1]:g}) mm")
    shift = (offset[0] - (xmin + xmax) / 2, offset[1] - (ymin + ymax) / 2)
    return Keyboard(name, tuple(_finish(keys, shift, pitch[0])), pitch, case, travel, actuation, hysteresis,
                    keycap, height, source, case_color)


OVERLAP_ALLOWED_MM = 1.0   # keys may reach this far into each other as they stand
SLIGHT_OVERLAP = 0.25      # of the smaller key's extent: two keys reaching no further into each other meet


def _trim_slight_overlaps(keys: list[Key]) -> list[Key]:
    """Keys that reach slightly into each other, square to one another, meet halfway instead: each gives
    up half the overlap on its facing side. KLE draws keys inset, so its files overlap keys that stand
    apart on the keyboard (Apple's half-height arrows, 0.611 u each in a 1.111 u row, 2.1 mm into each
    other). Deeper or turned overlaps are left for `_check_overlaps` to refuse."""
    n = len(keys)
    if n < 2:
        return keys
    c = np.array([k.center for k in keys])
    h = np.array([k.size for k in keys]) / 2
    a = np.radians([k.angle_deg for k in keys])
    simple = np.array([k.secondary is None for k in keys])
    trims = np.zeros((n, 2, 2))          # per key: along its x and y, on its - and + side (mm)
    for i in range(n - 1):
        j = np.arange(i + 1, n)
        j = j[simple[i] & simple[j] & (np.abs(a[j] - a[i]) < 1e-9)]
        if not len(j):
            continue
        u, v = np.array([math.cos(a[i]), math.sin(a[i])]), np.array([-math.sin(a[i]), math.cos(a[i])])
        d = c[j] - c[i]
        local = np.stack([d @ u, d @ v], 1)                       # j's centre in i's frame
        depth = h[i] + h[j] - np.abs(local)                       # overlap along x and y
        for k, (dx, dy), (ox, oy) in zip(j, local, depth):
            if ox <= OVERLAP_ALLOWED_MM or oy <= OVERLAP_ALLOWED_MM:     # apart, or allowed as they stand
                continue
            axis = 0 if ox < oy else 1
            o = (ox, oy)[axis]
            if o > SLIGHT_OVERLAP * 2 * min(h[i][axis], h[k][axis]):
                continue
            side = int((dx, dy)[axis] > 0)                        # which side of i faces k
            trims[i, axis, side] = max(trims[i, axis, side], o / 2)
            trims[k, axis, 1 - side] = max(trims[k, axis, 1 - side], o / 2)
    out = []
    for key, trim in zip(keys, trims):
        if not trim.any():
            out.append(key)
            continue
        size = (float(key.size[0] - trim[0].sum()), float(key.size[1] - trim[1].sum()))
        shift = ((trim[0, 0] - trim[0, 1]) / 2, (trim[1, 0] - trim[1, 1]) / 2)      # the centre moves off the cut
        cx, cy = key.center
        centre = _rotate((cx + shift[0], cy + shift[1]), key.center, key.angle_deg)
        out.append(replace(key, center=(float(centre[0]), float(centre[1])), size=size))
    return out


def _check_overlaps(keys: list[Key], source: str) -> None:
    """Refuse keys lying on top of each other (a press could not say which one it hit), turned ones
    (a split board's thumb cluster) included. Keys are compared by their main rectangles: two overlap
    where they reach more than 1 mm into each other along every axis that could separate them (each
    rectangle's two edge directions); touching edges are fine."""
    if len(keys) < 2:
        return
    c = np.array([k.center for k in keys])
    h = np.array([k.size for k in keys]) / 2
    a = np.radians([k.angle_deg for k in keys])
    u = np.stack([np.cos(a), np.sin(a)], 1)          # each key's own x and y directions
    v = np.stack([-np.sin(a), np.cos(a)], 1)
    d = c[None, :, :] - c[:, None, :]
    def reach(k_u, k_v, k_h, axis):       # a rectangle's half extent along `axis`
        return k_h[..., 0] * np.abs(np.sum(k_u * axis, -1)) + k_h[..., 1] * np.abs(np.sum(k_v * axis, -1))

    depth = np.full((len(keys), len(keys)), np.inf)
    for axis in (u[:, None, :], v[:, None, :], u[None, :, :], v[None, :, :]):   # i's two, then j's two
        both = reach(u[:, None, :], v[:, None, :], h[:, None, :], axis) + \
            reach(u[None, :, :], v[None, :, :], h[None, :, :], axis)
        depth = np.minimum(depth, both - np.abs(np.sum(d * axis, -1)))
    overlap = depth > OVERLAP_ALLOWED_MM
    np.fill_diagonal(overlap, False)
    if overlap.any():
        i, j = map(int, np.argwhere(overlap)[0])
        shown = [(_main_legends(k.labels) or [f"blank key no. {k.index + 1}"])[0] for k in (keys[i], keys[j])]
        raise KeyboardError(f"{source}: keys {shown[0]!r} and {shown[1]!r} lie on top "
                            "of each other")


def _colour(value: Any, where: str) -> tuple[float, float, float, float]:
    """KLE's CSS-style colour '#rgb' or '#rrggbb' -> RGBA in 0-1."""
    text = value.strip().lstrip("#") if isinstance(value, str) else ""
    if len(text) == 3:
        text = "".join(ch * 2 for ch in text)
    try:
        if len(text) != 6:
            raise ValueError
        rgb = [int(text[i:i + 2], 16) / 255 for i in (0, 2, 4)]
    except ValueError:
        raise KeyboardError(f"{where} must be a colour like '#cccccc', not {value!r}") from None
    return (*rgb, 1.0)


class _Meta:
    """Typed, validated access to the metadata object, so every bad value gets a one-line message."""

    def __init__(self, meta: dict, source: str) -> None:
        self.meta, self.source = meta, source

    def number(self, key: str, default: float) -> float:
        value = self.meta.get(key, default)
        if not _is_number(value) or value <= 0:
            raise KeyboardError(f"{self.source}: metadata {key!r} must be a positive number, not {value!r}")
        return float(value)

    def pair(self, key: str, default: Point, positive: bool, scalar: bool = False) -> Point:
        value = self.meta.get(key, default)
        if scalar and _is_number(value):
            value = (value, value)
        if not (isinstance(value, (list, tuple)) and len(value) == 2 and all(map(_is_number, value))
                and (not positive or min(value) > 0)):
            raise KeyboardError(f"{self.source}: metadata {key!r} must be {'a positive number or ' * scalar}"
                                f"[x, y] of {'positive ' * positive}numbers, not {value!r}")
        return (float(value[0]), float(value[1]))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _layout(rows: list, pitch: Point, source: str) -> list[Key]:
    """Run KLE's cursor over the rows; keys get geometry in mm (y up, not yet centred) and no chars."""
    px, py = pitch
    x = y = r = rx = ry = 0.0
    colour = None
    align = 4
    decal = False          # KLE's 'd': the next "key" is a printed label on the case, not a key
    w, h, x2, y2, w2, h2 = _KEY_RESET
    keys: list[Key] = []
    for row_no, row in enumerate(rows, 1):
        if not isinstance(row, list):
            where = "the metadata object must be the first element" if isinstance(row, dict) else "not a list"
            raise KeyboardError(f"{source}: row {row_no}: {where}")
        for pos, item in enumerate(row):
            if isinstance(item, str) and decal:
                x += w
                w, h, x2, y2, w2, h2 = _KEY_RESET
                decal = False
            elif isinstance(item, str):
                angle = -r + 0.0  # clockwise on KLE's y-down screen is negative here; + 0.0 avoids -0.0
                origin = (rx * px, -ry * py)
                center = _rotate(((x + w / 2) * px, -(y + h / 2) * py), origin, angle)
                sw, sh = w2 or w, h2 or h
                secondary = None
                if (x2, y2, sw, sh) != (0, 0, w, h):
                    sc = _rotate(((x + x2 + sw / 2) * px, -(y + y2 + sh / 2) * py), origin, angle)
                    secondary = (sc, (sw * px, sh * py))
                labels = [""] * 12
                for line, place in zip(item.split("\n"), _LABEL_PLACES[align]):
                    if place >= 0:
                        labels[place] = line
                keys.append(Key(len(keys), item, "", center, (w * px, h * py), angle, None, None, secondary, colour,
                                tuple(labels)))
                x += w
                w, h, x2, y2, w2, h2 = _KEY_RESET
            elif isinstance(item, dict):
                props = {p: item[p] for p in _ROW_PROPS if p in item}
                for p, v in props.items():
                    if not _is_number(v) or (p in _SIZE_PROPS and v <= 0):
                        kind = "a positive number" if p in _SIZE_PROPS else "a number"
                        raise KeyboardError(f"{source}: row {row_no}, item {pos + 1}: {p!r} must be {kind}, "
                                            f"not {v!r}")
                if pos and {"r", "rx", "ry"} & props.keys():
                    raise KeyboardError(f"{source}: row {row_no}: rotation (r, rx, ry) may only be set "
                                        "before the row's first key")
                if "c" in item:
                    colour = _colour(item["c"], f"{source}: row {row_no}, item {pos + 1}: 'c'")
                decal = decal or bool(item.get("d", False))
                if "a" in item:
                    if item["a"] not in range(8) or isinstance(item["a"], bool):
                        raise KeyboardError(f"{source}: row {row_no}, item {pos + 1}: 'a' must be an alignment "
                                            f"0-7, not {item['a']!r}")
                    align = item["a"]
                r = props.get("r", r)
                if "rx" in props or "ry" in props:
                    rx, ry = props.get("rx", rx), props.get("ry", ry)
                    x, y = rx, ry
                x += props.get("x", 0)
                y += props.get("y", 0)
                if "w" in props:
                    w = w2 = props["w"]
                if "h" in props:
                    h = h2 = props["h"]
                x2, y2 = props.get("x2", x2), props.get("y2", y2)
                w2, h2 = props.get("w2", w2), props.get("h2", h2)
            else:
                raise KeyboardError(f"{source}: row {row_no}, item {pos + 1}: expected a legend string or a "
                                    f"property object, not {item!r}")
        y += 1
        x = rx
    if not keys:
        raise KeyboardError(f"{source}: the layout has no keys")
    return keys


def _rotate(p: Point, origin: Point, deg: float) -> Point:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    dx, dy = p[0] - origin[0], p[1] - origin[1]
    return (origin[0] + c * dx - s * dy, origin[1] + s * dx + c * dy)


def _corners(center: Point, size: Point, deg: float) -> list[Point]:
    return [_rotate((center[0] + sx * size[0] / 2, center[1] + sy * size[1] / 2), center, deg)
            for sx in (-1, 1) for sy in (-1, 1)]


def _key_corners(keys: Any) -> list[Point]:
    return [p for k in keys for c, s in k.rects() for p in _corners(c, s, k.angle_deg)]


def _bounds(keys: Any) -> tuple[float, float, float, float]:
    xs, ys = zip(*_key_corners(keys))
    return (min(xs), min(ys), max(xs), max(ys))


def _finish(keys: list[Key], shift: Point, pitch_x: float) -> list[Key]:
    """Move the keys into the case frame and give each its name and characters (the space rule needs all)."""
    def move(p: Point) -> Point:  # rounded to 1 nm, so that float noise does not show in reports
        return (round(p[0] + shift[0], 6), round(p[1] + shift[1], 6))

    out = []
    for key in keys:
        lines = _main_legends(key.labels)
        unshifted = shifted = None
        if len(lines) >= 2:
            shifted, unshifted = (ch if _printable_char(ch) else None for ch in lines[:2])
            if shifted and not unshifted:
                # A keypad key ('7' over 'Home'): it types its character with Num Lock on, as a computer
                # starts; its function (Shift's, there) types nothing.
                shifted, unshifted = None, shifted
            if shifted is None and unshifted and unshifted.isalpha():
                # A letter under a legend it does not type ('∧' over 'Q' on a Symbolics board, a national
                # alphabet's letter beside the Latin one): a letter key, as a single-letter legend is.
                unshifted, shifted = unshifted.lower(), unshifted.upper()
            named = [n for n in map(_key_name, lines) if n in NAMED_KEYS]
            name = unshifted.lower() if unshifted else (named or [" ".join(lines).lower()])[0]
        elif not lines:
            # 2u: an ortholinear board's space bar (Planck's) is a blank 2u key; a full-size one's is 6.25u.
            wide = key.size[0] >= 2 * pitch_x - 1e-6
            name = "space" if wide and not any(_below(o, key) for o in keys) else ""
        elif _printable_char(lines[0]):
            unshifted = lines[0].lower()
            shifted = lines[0].upper() if lines[0].isalpha() else None
            name = unshifted
        else:
            name = _key_name(lines[0])
        unshifted = unshifted or _NAMED_CHARS.get(name)
        secondary = (move(key.secondary[0]), key.secondary[1]) if key.secondary else None
        out.append(replace(key, name=name, unshifted=unshifted, shifted=shifted, center=move(key.center),
                           secondary=secondary))
    if not any(k.name == "backspace" for k in out):
        # Apple's and Commodore's keyboards call the key that erases to the left Delete (a PC's Delete,
        # which erases to the right, stands beside a Backspace): with no Backspace, that key is it.
        eraser = next((k for name in _BACKSPACE_ELSEWHERE for k in out if k.name == name), None)
        if eraser is not None:
            out[eraser.index] = replace(eraser, name="backspace")
    return out


def _key_name(legend: str) -> str:
    """A legend as the name of the key it labels, lower-case: aliases ("Return" is Enter), symbols alone
    or beside the name ("⇧ Shift", "⏎", KLE's icons of them), a side ("Left Shift", "RShift") and a
    name spelled down the keycap ("S H I F T", Commodore's) read as the key typist knows; anything else
    as it stands."""
    for icon, symbol in _KLE_ICONS:
        legend = icon.sub(f" {symbol} ", legend)
    name = " ".join(legend.lower().split())
    if re.fullmatch(r"(?:\S )+\S", name):            # spelled down the keycap
        name = name.replace(" ", "")
    if name in _NAME_SYMBOLS:
        return _NAME_SYMBOLS[name]
    bare = " ".join(name.translate({ord(c): " " for c in (*_NAME_SYMBOLS, "←", "→")}).split())
    symbol = next((_NAME_SYMBOLS[c] for c in name if c in _NAME_SYMBOLS), None)
    for text in (bare, *(bare[len(side):] for side in _SIDES if bare.startswith(side))):
        known = _ALIASES.get(text, text)
        # The name beside a symbol must agree with it: "⇧ Tab" is not a Tab key.
        if known in NAMED_KEYS and symbol in (None, known):
            return known
    return _ALIASES.get(name, name)


def _main_legends(labels: tuple[str, ...]) -> list[str]:
    """What the key types, by where its legends sit: [shifted, unshifted] for one on the top row and
    one on the bottom row (left or centre), else the one main legend, else none. Legends on the right
    (AltGr's) and on the front face (a layer's: a keypad, Fn) are not what the key types by itself,
    unless they are all the key has: right-aligned legends (Apple's "delete", "return") are its own, and
    so are a front-printed keycap's (KLE's "stealth" sets), two side by side read as a top and a bottom
    one (the shifted one left: "! 1"). KLE's HTML line breaks and entities are read as text
    ("Caps<br>Lock", "&larr;")."""
    clean = [" ".join(html.unescape(re.sub(r"<br\s*/?>", " ", t, flags=re.I)).split()) for t in labels]
    top, middle, bottom = (next((clean[i] for i in row if clean[i]), "") for row in ((0, 1), (3, 4), (6, 7)))
    if not (top or middle or bottom):
        top, middle, bottom = clean[2], clean[5], clean[8]
    if not (top or middle or bottom):
        left, centre, right = clean[9:12]
        top, bottom = (left, right) if left and right else ("", left or centre or right)
    if top and bottom:
        return [top, bottom]
    main = top or middle or bottom
    return [main] if main else []


def _printable_char(text: str) -> bool:
    return len(text) == 1 and " " < text <= "~"


def _below(other: Key, key: Key) -> bool:
    """Whether ``other`` sits lower on the keyboard than ``key`` and overlaps it from side to side, in
    ``key``'s own frame: a turned row's neighbours are beside its keys, not below them (an unlabelled
    space bar in a row turned 8 deg read as no Space, its neighbour's centre 0.2 mm under its edge)."""
    a = math.radians(key.angle_deg)
    dx, dy = other.center[0] - key.center[0], other.center[1] - key.center[1]
    along, across = dx * math.cos(a) + dy * math.sin(a), -dx * math.sin(a) + dy * math.cos(a)
    return across < -key.size[1] / 2 and abs(along) < (other.size[0] + key.size[0]) / 2
