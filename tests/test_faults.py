"""Injected faults: typist notices each from what a real robot senses and finishes exactly, or stops
with one line and the arms lifted; `typed` is always what the computer received, never a silent wrong
character. (The simulator's side of each fault: typist/drivers/sim_faults.py.)"""
import json

import pytest
from layouts import no_caps_lock_60

from typist import cli
from typist.drivers.sim_faults import FaultSpecError, parse_fault
from typist.keyboard import builtin_keyboard

TEXT = "the quick brown fox"


def typist_type(capsys, *args, text=TEXT, keyboard="E", seed=2):
    code = cli.main(["type", text, "--keyboard", keyboard, "--seed", str(seed), "--json", *args])
    out = capsys.readouterr().out
    return code, json.loads(out)


@pytest.mark.parametrize("spec, recoverable, noticed", [
    ("bump@6:12,3", True, None),
    ("chatter:o", True, "registered 2 times"),
    ("lose@4", True, "registered nothing"),
    ("late@4", True, "registered nothing"),
    ("camera:black@0", True, "black image"),
    ("camera:frozen@0", True, "same image again"),
    ("camera:none@0", True, "no image"),
    ("lag:left", True, "lag their commands"),
    ("dead:q", False, "dead key"),
    ("sticky:u", False, None),
    ("stall:right@5", False, None),
])
def test_each_fault_is_noticed_and_handled(capsys, spec, recoverable, noticed):
    code, run = typist_type(capsys, "--fault", spec)
    (fault,) = run["faults"]
    assert fault["spec"] == spec and fault["injected"], fault
    assert TEXT.startswith(run["typed"]), run          # never a wrong character left standing
    assert run["safety"]["violations"] == 0
    if recoverable:
        assert code == 0 and run["exact"], run
    else:
        assert code == 1 and not run["exact"] and run["stopped"], run
        assert len(run["stopped"].splitlines()) == 1
    if noticed:
        assert any(noticed in r["what"] for r in run["recovered"]), run["recovered"]


def test_a_chattering_last_key_is_erased_too(capsys):
    """The text's last key chatters: its echo comes after the whole text has been typed, and is erased
    before the run ends (it was left standing, "the foxx", with a note saying it was erased)."""
    code, run = typist_type(capsys, "--fault", "chatter:x", text="the fox")
    assert code == 0 and run["exact"] and run["typed"] == "the fox", run
    assert any("registered 2 times" in r["what"] for r in run["recovered"]), run["recovered"]


def test_a_chattering_caps_lock_is_left_for_shift(capsys):
    """'HELLO WORLD' is typed with Caps Lock (many Shifts saved); a Caps Lock whose every press toggles
    it twice never goes on, and typing gave up at the first letter. It is avoided once it chatters, and
    the capitals get their Shifts."""
    code, run = typist_type(capsys, "--fault", "chatter:caps lock", text="HELLO WORLD ok", keyboard="A", seed=2)
    assert code == 0 and run["exact"], run
    assert any("capitals are typed with Shift" in r["what"] for r in run["recovered"]), run["recovered"]


def test_a_stuck_key_and_a_blocked_arm_say_so(capsys):
    _, sticky = typist_type(capsys, "--fault", "sticky:u")
    assert "'u' key stays down" in sticky["stopped"]
    _, stalled = typist_type(capsys, "--fault", "stall:right@5")
    assert "did not reach its goal" in stalled["stopped"] and "fingers lifted" in stalled["stopped"]


def test_a_dead_key_with_another_way_is_typed_that_way(capsys):
    """Keyboard A's numpad types '5' too: a dead main-row '5' is avoided, and the text still comes out."""
    code, run = typist_type(capsys, "--fault", "dead:5", text="a5b5", keyboard="A", seed=1)
    assert code == 0 and run["exact"], run
    assert any("dead key, avoided" in r["what"] for r in run["recovered"])


def test_a_dead_key_in_a_tilted_keyboards_row_not_pressed_yet_is_a_dead_key(capsys):
    """Keyboard A up on its feet at 10 degrees: its front rows stand lower than the home row (the '.'
    row 3.3 mm). A silent press there, before that arm has pressed in the row, stops at a key bottom
    lower than the home row's: still a key (pressed again, then avoided for the numpad's '.'), not
    "no key there" (which looked for the keyboard again and again, then gave up)."""
    code, run = typist_type(capsys, "--fault", "dead:.", "--tilt", "10", text="a.", keyboard="A", seed=1)
    assert code == 0 and run["exact"], run
    assert any("dead key, avoided" in r["what"] for r in run["recovered"])
    assert not any("found no key there" in r["what"] for r in run["recovered"]), run["recovered"]


def test_a_dead_shift_is_typed_around_with_caps_lock(capsys):
    """Keyboard A's left Shift dead: 'H' has no Shift left on the other arm's side, and is typed with
    Caps Lock (it stopped there before, the wrong small 'h' left standing)."""
    code, run = typist_type(capsys, "--fault", "dead:shift", text="Hi W", keyboard="A", seed=1)
    assert code == 0 and run["exact"], run
    assert any("'shift' key registered nothing in 2 presses" in r["what"] for r in run["recovered"])


def test_a_stop_on_a_dead_key_takes_back_the_wrong_try_before_it(capsys, tmp_path):
    # A 60% board without Caps Lock, its left Shift dead: once the dead Shift is found no way is left
    # to type 'P' (the left arm cannot press it across the middle while the right holds its Shift: too
    # far), and the small 'p' its press gave is erased before the run stops (it stayed).
    layout = no_caps_lock_60(tmp_path)
    code = cli.main(["type", "Po", "--keyboard-file", str(layout), "--seed", "0", "--json", "--fault", "dead:shift"])
    run = json.loads(capsys.readouterr().out)
    assert code == 1 and "needs a Shift key" in run["stopped"], run
    assert run["typed"] == "", run


@pytest.mark.parametrize("spec, message", [
    ("bump@x", "is not a fault"),
    ("bump@2:40,1", "0-30 mm"),
    ("bump@2:5,nan", "is not a fault"),
    ("bump@2:5,1e400", "0-30 mm"),
    ("dead:zz", "has no key 'zz'"),
    ("lose@99", "past the end"),
    ("stall:middle@1", "is not a fault"),
    ("camera:blurry@1", "is not a fault"),
])
def test_malformed_fault_specs_are_refused(spec, message):
    with pytest.raises(FaultSpecError, match=message):
        parse_fault(spec, builtin_keyboard("E"), limit=10)


def test_a_key_named_with_a_space_can_be_faulted():
    assert parse_fault("dead:caps lock", builtin_keyboard("E")).key == "caps lock"


def test_faults_are_for_the_simulator_only(capsys):
    code = cli.main(["type", "hi", "--robot", "thormang3", "--key-topic", "/k", "--fault", "lose@0"])
    assert code == 2 and "simulator" in capsys.readouterr().err


def test_a_key_the_finger_holding_shift_puts_down_beside_it_moves_shifts_aim(capsys, tmp_path):
    """A fuzzed layout (benchmarks/layout_fuzz.py, seed 1053) whose Caps Lock sits right over Shift's edge,
    bumped 10 mm and 3 deg at character 20: the left finger holding Shift for 'J' sank on after Shift's
    keystroke and put Caps Lock down too, after its own press had returned. Nobody took that key-down
    for the holding finger's (the other arm's press on 'J' was nudged away from Caps Lock instead): 'j'
    for 'J' four times over, and typing gave up at character 32. Now Shift aims away from it next time."""
    from layouts import write_layout
    layout = [{'height_mm': 10.4, 'name': 'caps-over-shift', 'pitch_mm': 20.49, 'travel_mm': 1.9},
              [{'r': 0, 'rx': 0, 'ry': 0.0, 'x': 0}, '~\n`', '!\n1', '@\n2', '#\n3', '$\n4', {'x': 0.28}, '%\n5', '^\n6',
               '&\n7', {'x': 1.01}, '*\n8', '(\n9', ')\n0', {'x': 1.29}, '_\n-', '+\n=', {'w': 2}, 'Backspace'],
              [{'r': 0, 'rx': 0, 'ry': 1.0, 'x': 0}, {'w': 1.76}, 'Tab', 'Q', 'W', {'x': 0.58}, 'E', {'x': 0.29}, 'R', 'T',
               'Y', 'U', 'I', 'O', 'P', '{\n[', '}\n]', {'w': 1.12}, '|\n\\'],
              [{'r': 0, 'rx': 0, 'ry': 2.0, 'x': 0.72}, {'w': 1.66}, 'Caps Lock', 'A', 'S', 'D', {'x': 0.63}, 'F', 'G', 'H',
               {'x': 0.75}, 'J', 'K', 'L', ':\n;', '"\n\'', {'w': 2.25}, 'Enter'],
              [{'r': 0, 'rx': 0, 'ry': 3.0, 'x': 0}, {'w': 2.87}, 'Shift', 'Z', 'X', 'C', 'V', 'B', 'N', {'x': 1.42}, 'M',
               {'x': 0.11}, '<\n,', '>\n.', {'x': 1.15}, '?\n/', {'w': 2.75}, 'Shift'],
              [{'r': 0, 'rx': 0, 'ry': 4.0, 'x': 0}, {'w': 1.25}, 'Ctrl', {'w': 1.25}, {'x': 1.3}, 'Win', {'w': 1.48},
               {'x': 1.23}, 'Alt', {'w': 6.25}, '', {'w': 1.0}, 'Alt', {'w': 1.25}, 'Win', {'w': 1.25}, 'Menu', {'w': 1.25},
               'Ctrl']]
    path = write_layout(tmp_path, layout)
    text = "Quick wafting zephyrs vex bold Jim; 42 + 17 = 59?"
    code = cli.main(["type", text, "--keyboard-file", str(path), "--seed", "1353", "--randomize",
                     "--yaw-range", "15", "--fault", "bump@20:10,3", "--json"])
    run = json.loads(capsys.readouterr().out)
    assert code == 0 and run["typed"] == text and run["exact"], run
    assert run["corrections"] <= 2 and run["safety"]["violations"] == 0, run


def test_calibrate_says_what_it_noticed(capsys):
    """`typist calibrate` lists what the robot noticed and dealt with, as `typist type` does (it printed
    only its table, the camera and the key frame)."""
    code = cli.main(["calibrate", "--keyboard", "E", "--policy", "scripted", "--fault", "camera:black@0"])
    out = capsys.readouterr().out
    assert code == 0 and "noticed at" in out and "black image" in out, out


def test_bench_takes_calibration_faults(capsys):
    code = cli.main(["bench", "--keyboard", "E", "--trials", "1", "--policy", "scripted", "--json",
                     "--fault", "camera:black@0", "--fault", "chatter:a"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and payload["faults"] == ["camera:black@0", "chatter:a"]
    (row,) = payload["rows"]
    assert row["trials"] == 1
