"""Keyboard layouts written out for the tests (KLE rows), so that they need nothing beside the checkout."""
import json
from pathlib import Path

from typist.keyboard import Keyboard, load_keyboard


def ansi_60_rows() -> list:
    """A 60% ANSI board: the standard rows, Caps Lock and a Shift at each end."""
    return [
        ["~\n`", "!\n1", "@\n2", "#\n3", "$\n4", "%\n5", "^\n6", "&\n7", "*\n8", "(\n9", ")\n0", "_\n-", "+\n=",
         {"w": 2}, "Backspace"],
        [{"w": 1.5}, "Tab", *"QWERTYUIOP", "{\n[", "}\n]", {"w": 1.5}, "|\n\\"],
        [{"w": 1.75}, "Caps Lock", *"ASDFGHJKL", ":\n;", "\"\n'", {"w": 2.25}, "Enter"],
        [{"w": 2.25}, "Shift", *"ZXCVBNM", "<\n,", ">\n.", "?\n/", {"w": 2.75}, "Shift"],
        [{"w": 1.25}, "Ctrl", {"w": 1.25}, "Win", {"w": 1.25}, "Alt", {"w": 6.25}, "", {"w": 1.25}, "Alt",
         {"w": 1.25}, "Win", {"w": 1.25}, "Menu", {"w": 1.25}, "Ctrl"],
    ]


def write_layout(tmp_path: Path, data, name: str = "kb.json") -> Path:
    """A layout file: `data` as JSON (or as the text given)."""
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return path


def one_shift_60(tmp_path: Path) -> Keyboard:
    """The 60% board with its right Shift taken out (a key that types nothing in its place)."""
    rows = ansi_60_rows()
    rows[3][-1] = "Fn"
    return load_keyboard(write_layout(tmp_path, [{"name": "one-shift-60"}, *rows], "one-shift-60.json"))


def no_caps_lock_60(tmp_path: Path) -> Path:
    """The 60% board with Caps Lock taken out."""
    rows = ansi_60_rows()
    rows[2][1] = "Ctrl"
    return write_layout(tmp_path, [{"name": "no-caps-60"}, *rows], "no-caps-60.json")
