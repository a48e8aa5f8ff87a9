"""Which key of the layout a keyboard report names: "#N" (the emulator's: key N), a Linux key code
("KEY_Q", from the keyboard's input device) or a key's name.

A Linux key code says where a key sits on the keyboard, not what its keycap says: KEY_Q is the first
letter key of the top row on every keyboard, labelled 'Q' on a QWERTY one and 'A' on an AZERTY one
(the computer's keymap turns the code into 'a'). So where the layout's four alphanumeric rows read as
a standard ANSI or ISO keyboard's (the same number of character keys), a code of those rows names the
key at its place, left to right; elsewhere, on a layout whose letters lie where QWERTY's do (split,
turned, ortholinear), it names the key that types its QWERTY character. The named keys and the
keypad's are found by name on any layout (the two Shifts and the two '5's told apart by where they
lie). A layout with neither (letters not QWERTY's, rows not standard: the Programmer's Keyboard) cannot
be read by codes: `check_codes_readable` says so before the robot moves.
"""
from __future__ import annotations

import functools
from typing import Callable

from ..keyboard import NAMED_KEYS, Key, Keyboard, KeyboardError

# Linux input key codes (linux/input-event-codes.h) of the keys typist types with: what each types on
# a QWERTY layout, or the name of its key.
QWERTY_CODES = {
    **{f"KEY_{c.upper()}": c for c in "abcdefghijklmnopqrstuvwxyz1234567890"},
    "KEY_SPACE": "space", "KEY_ENTER": "enter", "KEY_TAB": "tab", "KEY_BACKSPACE": "backspace",
    "KEY_CAPSLOCK": "caps lock", "KEY_LEFTSHIFT": "shift", "KEY_RIGHTSHIFT": "shift", "KEY_MINUS": "-",
    "KEY_EQUAL": "=", "KEY_LEFTBRACE": "[", "KEY_RIGHTBRACE": "]", "KEY_BACKSLASH": "\\", "KEY_SEMICOLON": ";",
    "KEY_APOSTROPHE": "'", "KEY_GRAVE": "`", "KEY_COMMA": ",", "KEY_DOT": ".", "KEY_SLASH": "/",
    **{f"KEY_KP{d}": d for d in "0123456789"}, "KEY_KPMINUS": "-", "KEY_KPPLUS": "+", "KEY_KPASTERISK": "*",
    "KEY_KPSLASH": "/", "KEY_KPDOT": ".", "KEY_KPENTER": "enter",
}

_QWERTY_ROWS = ("qwertyuiop", "asdfghjkl", "zxcvbnm")
# The character keys of a standard keyboard's four alphanumeric rows, back to front and left to right,
# by their codes (Tab, Caps Lock, the Shifts, Enter and Backspace are found by name on any layout).
# An ISO board has one key more at the home row's end and one beside the left Shift (KEY_102ND).
_NUMBER_ROW = ("KEY_GRAVE", *(f"KEY_{d}" for d in "1234567890"), "KEY_MINUS", "KEY_EQUAL")
_TOP = (*(f"KEY_{c.upper()}" for c in "qwertyuiop"), "KEY_LEFTBRACE", "KEY_RIGHTBRACE")
_HOME = (*(f"KEY_{c.upper()}" for c in "asdfghjkl"), "KEY_SEMICOLON", "KEY_APOSTROPHE")
_BOTTOM = (*(f"KEY_{c.upper()}" for c in "zxcvbnm"), "KEY_COMMA", "KEY_DOT", "KEY_SLASH")
STANDARD_ROWS = {
    "ANSI": (_NUMBER_ROW, (*_TOP, "KEY_BACKSLASH"), _HOME, _BOTTOM),
    "ISO": (_NUMBER_ROW, _TOP, (*_HOME, "KEY_BACKSLASH"), ("KEY_102ND", *_BOTTOM)),
}
# Codes found by their key's name or keypad place on any layout (the named keys, the keypad's).
_BY_NAME_ANYWHERE = frozenset(c for c, what in QWERTY_CODES.items() if what in NAMED_KEYS or c.startswith("KEY_KP"))
ROW_GAP = 0.25          # of the pitch: keys further apart than this in a row are another block (the keypad)


def letters_are_qwerty(keyboard: Keyboard) -> bool:
    """Whether the letters lie as on a QWERTY keyboard: each of its three letter rows left to right,
    neighbours less than a row apart in height (split and turned halves included), the rows back to
    front."""
    at = {}
    for key in keyboard.keys:
        if len(key.name) == 1 and key.name.isalpha():
            at.setdefault(key.name, key.center)
    if not all(c in at for row in _QWERTY_ROWS for c in row):
        return False
    pitch_y = keyboard.pitch[1]
    for row in _QWERTY_ROWS:
        for a, b in zip(row, row[1:]):
            if not (at[b][0] > at[a][0] and abs(at[b][1] - at[a][1]) < 0.6 * pitch_y):
                return False
    return at["q"][1] > at["a"][1] > at["z"][1]


def _character_rows(keyboard: Keyboard) -> list[list[Key]]:
    """The layout's rows of unturned character keys, back to front, each its run of keys that holds a
    letter or a digit (the main block, not the keypad beside it), left to right."""
    keys = [k for k in keyboard.keys if k.unshifted and k.name not in NAMED_KEYS and abs(k.angle_deg) < 1e-6
            and k.secondary is None]
    keys.sort(key=lambda k: -k.center[1])
    rows: list[list[Key]] = []
    for key in keys:
        if rows and abs(rows[-1][0].center[1] - key.center[1]) < 0.4 * keyboard.pitch[1]:
            rows[-1].append(key)
        else:
            rows.append([key])
    out = []
    for row in rows:
        row.sort(key=lambda k: k.center[0])
        runs = [[row[0]]]
        for a, b in zip(row, row[1:]):
            gap = (b.center[0] - b.size[0] / 2) - (a.center[0] + a.size[0] / 2)
            if gap > ROW_GAP * keyboard.pitch[0]:
                runs.append([b])
            else:
                runs[-1].append(b)
        main = [r for r in runs if any(k.unshifted.isalnum() for k in r)]
        if main:
            out.append(max(main, key=len))
    return out


def positional_codes(keyboard: Keyboard) -> dict[str, Key] | None:
    """Each alphanumeric key code's key by its place: the layout's last four rows of ten character keys
    or more, read as a standard ANSI or ISO keyboard's; None where they are not such rows."""
    rows = [r for r in _character_rows(keyboard) if len(r) >= 10]     # (not the keypad's 0 and . alone)
    if len(rows) < 4:
        return None
    rows = rows[-4:]
    for standard in STANDARD_ROWS.values():
        if all(len(r) == len(codes) for r, codes in zip(rows, standard)):
            return {code: key for r, codes in zip(rows, standard) for code, key in zip(codes, r)}
    return None


def check_codes_readable(keyboard: Keyboard) -> None:
    """Refuse, before the robot moves, a layout whose keys a keyboard's key codes cannot name: letters
    not where QWERTY's are, on rows that are not a standard keyboard's."""
    if not letters_are_qwerty(keyboard) and positional_codes(keyboard) is None:
        raise KeyboardError(
            f"the letters of '{keyboard.name}' do not lie where a QWERTY keyboard's do, and its rows are not "
            "a standard ANSI or ISO keyboard's: typist cannot tell which of its keys a key code from "
            "--key-device names (--key-topic reports the key itself)")


def key_reports(keyboard: Keyboard) -> Callable[[str], Key | None]:
    """What a keyboard report names, as a key of the layout: "#N" the key of index N (the emulator
    knows it), "KEY_..." a Linux key code, else a key's name. Where several keys fit (a full-size
    board's two Shifts, two Enters, two '5's), a left or right code is the leftmost or rightmost, a
    keypad code the one farthest from the letters, any other the one nearest them: the main block's
    (one map for every key of a layout kept the last of each name, so the left Shift's and the main
    '5', '-', '/' and Enter's reports named another key). Where the layout's rows read as a standard
    keyboard's, an alphanumeric code names the key at its place (module docstring): an ISO board's
    KEY_BACKSLASH is its key beside Enter ('#' on a UK one) and KEY_102ND the one beside the left Shift."""
    def fitting(what: str) -> list[Key]:
        if len(what) == 1:
            return [k for k in keyboard.keys if what in (k.name, k.unshifted, k.shifted)]
        return keyboard.named(what)

    placed = positional_codes(keyboard) or {}
    qwerty = letters_are_qwerty(keyboard)
    if qwerty and any(QWERTY_CODES[c] not in (k.name, k.unshifted) for c, k in placed.items()
                      if c in QWERTY_CODES and QWERTY_CODES[c].isalnum()):
        placed = {}         # a QWERTY board whose rows read otherwise than a standard one's: by name

    @functools.cache
    def resolve(ref: str) -> Key | None:
        if ref.startswith("#") and ref[1:].isdigit():
            i = int(ref[1:])
            return keyboard.keys[i] if i < len(keyboard.keys) else None
        if ref in placed:
            return placed[ref]
        if ref.startswith("KEY_") and (ref not in QWERTY_CODES or not (qwerty or ref in _BY_NAME_ANYWHERE)):
            return None
        keys = fitting(QWERTY_CODES.get(ref, ref))
        if not keys:
            return None
        if ref.startswith("KEY_LEFT"):
            return min(keys, key=lambda k: k.center[0])
        if ref.startswith("KEY_RIGHT"):
            return max(keys, key=lambda k: k.center[0])
        if ref.startswith("KEY_KP"):        # (a layout with no keypad sends no keypad codes)
            return max(keys, key=keyboard.main_distance) if len(keys) > 1 else None
        return min(keys, key=keyboard.main_distance)
    return resolve
