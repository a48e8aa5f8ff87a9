from typist.drivers.base import KeyEvent
from typist.editor import Editor
from typist.keyboard import builtin_keyboard

KB = builtin_keyboard("A")


def ev(name, down, t):
    return KeyEvent(KB.find(name).index, name, down, t)


def test_editor_applies_shift_and_backspace_like_a_text_editor():
    ed = Editor(KB)
    ed.feed([ev("shift", True, 0.0), ev("h", True, 0.1), ev("h", False, 0.15), ev("shift", False, 0.2),
             ev("i", True, 0.3), ev("x", True, 0.4), ev("backspace", True, 0.5), ev("1", True, 0.6)])
    assert ed.text == "Hi1"
    assert ed.keystrokes == 6
    ed.feed([ev("shift", True, 0.7), ev("1", True, 0.8), ev("space", True, 0.9)])
    assert ed.text == "Hi1! "


def test_events_are_applied_in_time_order():
    ed = Editor(KB)
    ed.feed([ev("b", True, 0.2), ev("a", True, 0.1)])
    assert ed.text == "ab"


def test_caps_lock_turns_letters_into_capitals_until_pressed_again_and_shift_gives_small_ones():
    ed = Editor(KB)
    ed.feed([ev("caps lock", True, 0.0), ev("caps lock", False, 0.05), ev("h", True, 0.1), ev("1", True, 0.2),
             ev("shift", True, 0.3), ev("i", True, 0.4), ev("1", True, 0.5), ev("shift", False, 0.6)])
    assert ed.text == "H1i!" and ed.caps_lock
    ed.feed([ev("caps lock", True, 0.7), ev("a", True, 0.8)])
    assert ed.text == "H1i!a" and not ed.caps_lock
    assert ed.keystrokes == 8
