"""What the computer makes of the keystrokes: the text a plain text editor would show.

Fed with keystroke events in order, it applies them as an editor does: a character key types its
character (the shifted one while a Shift key is down), Caps Lock turns letters into capitals until it
is pressed again (Shift then gives the small letter, as on Linux and Windows), Backspace deletes the
last character, other keys type nothing. Typing is judged against this, never against where the
fingers went.
"""
from __future__ import annotations

from .drivers.base import KeyEvent
from .keyboard import Keyboard


class Editor:
    def __init__(self, keyboard: Keyboard, text: str = "", caps_lock: bool = False):
        """`text`: what the editor already shows (a text being continued); `caps_lock`: the computer's
        Caps Lock at the start (Driver.caps_lock_on, where the keyboard's light tells)."""
        self.keyboard = keyboard
        self.chars: list[str] = list(text)
        self.low_water = len(self.chars)     # the shortest the text has been since a reader last reset this
        self.shift_down: set[int] = set()
        self.caps_lock = caps_lock     # the computer's Caps Lock (off at the start unless told)
        self.caps_lock_at_start = caps_lock
        self.keystrokes = 0            # key-down events seen

    @property
    def text(self) -> str:
        return "".join(self.chars)

    @property
    def shifted(self) -> bool:
        return bool(self.shift_down)

    def feed(self, events: list[KeyEvent]) -> None:
        for ev in sorted(events, key=lambda e: e.time):
            key = self.keyboard.keys[ev.key_index]
            if key.name == "shift":
                (self.shift_down.add if ev.down else self.shift_down.discard)(ev.key_index)
                if ev.down:
                    self.keystrokes += 1
                continue
            if not ev.down:
                continue
            self.keystrokes += 1
            if key.name == "caps lock":
                self.caps_lock = not self.caps_lock
                continue
            if key.name == "backspace":
                if self.chars:
                    self.chars.pop()
                    self.low_water = min(self.low_water, len(self.chars))
                continue
            ch = key.shifted if self.shifted != (self.caps_lock and key.is_letter) else key.unshifted
            if ch is None and self.shifted:
                ch = key.unshifted     # e.g. Shift + Space still types a space
            if ch is not None:
                self.chars.append(ch)
