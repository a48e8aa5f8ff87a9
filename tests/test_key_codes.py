"""Which layout key a Linux key code names (typist.drivers.key_codes): a code says where a key sits,
not what its keycap says, so a layout whose letters lie elsewhere than QWERTY's is read by place."""
import json

import pytest
from layouts import ansi_60_rows, write_layout

from typist.drivers.key_codes import QWERTY_CODES, check_codes_readable, key_reports
from typist.keyboard import KeyboardError, builtin_keyboard, load_keyboard


def relabelled(tmp_path, table: dict[str, str], name: str):
    """The 60% ANSI board with each legend in `table` replaced (a keycap set of another layout)."""
    rows = [[table.get(k, k) if isinstance(k, str) else k for k in row] for row in ansi_60_rows()]
    return load_keyboard(write_layout(tmp_path, [{"name": name}, *rows], f"{name}.json"))


@pytest.mark.parametrize("name", ["A", "C", "E", "laptop-a"])
def test_on_a_qwerty_board_every_code_names_the_key_that_types_its_character(name):
    kb = builtin_keyboard(name)
    resolve = key_reports(kb)
    for code, what in QWERTY_CODES.items():
        key = resolve(code)
        if len(what) == 1 and not code.startswith("KEY_KP"):
            assert key is not None and what in (key.unshifted, key.name), (code, key)
            assert kb.main_distance(key) == min(kb.main_distance(k) for k in kb.keys if what in (k.unshifted, k.name))


def test_an_iso_boards_key_beside_enter_and_beside_the_left_shift():
    # Linux gives an ISO board's key left of Enter ('#' on a UK one) KEY_BACKSLASH and the extra one
    # beside the left Shift ('\') KEY_102ND: read by name, '#' read as '\' and '\' as nothing.
    kb = builtin_keyboard("B")
    resolve = key_reports(kb)
    assert resolve("KEY_BACKSLASH").unshifted == "#"
    assert resolve("KEY_102ND").unshifted == "\\"
    assert resolve("KEY_LEFTSHIFT").center[0] < resolve("KEY_102ND").center[0] < resolve("KEY_Z").center[0]


def test_a_qwerty_board_whose_rows_read_otherwise_is_read_by_name(tmp_path):
    # Its '`' at the number row's right end: thirteen keys as on a standard row, but not in its order.
    rows = ansi_60_rows()
    rows[0] = [*rows[0][1:13], rows[0][0], *rows[0][13:]]
    resolve = key_reports(load_keyboard(write_layout(tmp_path, rows)))
    assert [resolve(c).unshifted for c in ("KEY_1", "KEY_GRAVE", "KEY_EQUAL", "KEY_Q")] == ["1", "`", "=", "q"]


def test_an_azerty_or_dvorak_keycap_set_is_read_by_place(tmp_path):
    azerty = relabelled(tmp_path, {"Q": "A", "A": "Q", "W": "Z", "Z": "W", ":\n;": "M", "M": "?\n,"}, "azerty")
    resolve = key_reports(azerty)
    assert [resolve(c).name for c in ("KEY_Q", "KEY_A", "KEY_W", "KEY_Z", "KEY_SEMICOLON", "KEY_M", "KEY_L")] == \
        ["a", "q", "z", "w", "m", ",", "l"]
    qwerty = [*"QWERTYUIOP", "{\n[", "}\n]", *"ASDFGHJKL", ":\n;", "\"\n'", *"ZXCVBNM", "<\n,", ">\n.", "?\n/"]
    dvorak_caps = ["\"\n'", "<\n,", ">\n.", *"PYFGCRL", "?\n/", "+\n=", *"AOEUIDHTNS", "_\n-", ":\n;", *"QJKXBMWVZ"]
    dvorak = relabelled(tmp_path, dict(zip(qwerty, dvorak_caps)), "dvorak")
    resolve = key_reports(dvorak)
    assert [resolve(c).name for c in ("KEY_Q", "KEY_S", "KEY_P", "KEY_F", "KEY_SPACE")] == ["'", "o", "l", "u", "space"]
    for kb in (azerty, dvorak):
        check_codes_readable(kb)                    # read by place: nothing refused


def unreadable(tmp_path):
    """A 60% board with its 'Q' and 'A' keycaps swapped and its '[' key gone: letters not QWERTY's, a top
    row that is no standard keyboard's (the Programmer's Keyboard is such a board)."""
    swap = {"Q": "A", "A": "Q"}
    rows = [[swap.get(k, k) if isinstance(k, str) else k for k in row if k != "{\n["] for row in ansi_60_rows()]
    return write_layout(tmp_path, rows, "unreadable.json")


def test_a_layout_whose_keys_codes_cannot_name_is_refused_before_the_robot_moves(tmp_path):
    # Nothing says which key a code comes from. A QWERTY board of any shape is read by name.
    with pytest.raises(KeyboardError, match="cannot tell which of its keys") as info:
        check_codes_readable(load_keyboard(unreadable(tmp_path)))
    assert "\n" not in str(info.value)
    turned = load_keyboard(write_layout(tmp_path, [[{"r": 8, "rx": 0, "ry": n}, *letters]
                                                   for n, letters in enumerate(("QWERTYUIOP", "ASDFGHJKL", "ZXCVBNM"))]))
    check_codes_readable(turned)
    assert key_reports(turned)("KEY_T").name == "t"


def test_the_cli_refuses_such_a_layout_on_the_real_robot_in_one_line(tmp_path, capsys):
    from typist import cli
    code = cli.main(["type", "a", "--keyboard-file", str(unreadable(tmp_path)), "--robot", "thormang3",
                     "--key-device", "/dev/input/none"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot tell which of its keys" in err
    assert len([line for line in err.splitlines() if line.strip()]) == 1


def test_typist_keyboards_says_which_layouts_the_real_robots_key_codes_cannot_name(tmp_path, capsys):
    from typist import cli
    for path, problem in ((unreadable(tmp_path), True), (write_layout(tmp_path, ansi_60_rows(), "ansi.json"), False)):
        assert cli.main(["keyboards", "--keyboard-file", str(path), "--json"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert report["usable"] and bool(report["key_device_problem"]) == problem
