"""Tests for typist.keyboard: KLE parsing on real-world presets, the built-in keyboards, and bad input."""

import math
from pathlib import Path

import pytest
from layouts import write_layout

from typist.keyboard import (
    BUILTIN_NAMES,
    TEXT_CHARS,
    Keyboard,
    KeyboardError,
    builtin_keyboard,
    load_keyboard,
    reference_keys,
)

U = 19.05
KLE_DIR = Path(__file__).resolve().parents[2] / "shared" / "reference" / "kle"
TABLE_3_CASES = {"A": (440, 150), "B": (460, 165), "C": (465, 160), "D": (465, 190), "E": (290, 140),
                 "laptop-a": (304, 212), "laptop-b": (340, 220)}


def preset(name: str) -> Keyboard:
    path = KLE_DIR / f"{name}.json"
    if not path.exists():
        pytest.skip(f"public KLE preset {path} is not present (shared/reference/kle missing)")
    return load_keyboard(path)


def relative(key, other) -> tuple[float, float]:
    return (key.center[0] - other.center[0], key.center[1] - other.center[1])


def assert_one_line_error(call, *words: str) -> str:
    with pytest.raises(KeyboardError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message and message
    for word in words:
        assert word in message, message
    return message


@pytest.mark.parametrize("name, count", [("ansi-104", 104), ("iso-105", 105), ("standard-60", 61)])
def test_presets_parse_with_defaults(name, count):
    kb = preset(name)
    assert len(kb.keys) == count
    assert kb.name == name and kb.pitch == (U, U)
    assert (kb.travel_mm, kb.actuation_mm, kb.hysteresis_mm, kb.height_mm) == (4.0, 2.0, 0.5, 25.0)
    assert kb.keycap_mm == pytest.approx(0.66 * U)
    xmin, ymin, xmax, ymax = kb.field_bounds
    assert kb.case_size == pytest.approx((xmax - xmin + 24, ymax - ymin + 24))
    assert ((xmin + xmax) / 2, (ymin + ymax) / 2) == pytest.approx((0, 0), abs=1e-9)
    a, l = reference_keys(kb)
    assert relative(l, a) == pytest.approx((8 * U, 0))
    assert kb.unsupported_chars(TEXT_CHARS) == []


def test_ansi_lookups_prefer_unshifted_then_main_block():
    kb = preset("ansi-104")
    one, shift = kb.key_for_char("!")
    assert (one.legend, shift) == ("!\n1", True)
    assert kb.key_for_char("1") == (one, False)
    a, shift = kb.key_for_char("A")
    assert (a.name, shift, kb.key_for_char("a")) == ("a", True, (a, False))
    enter, shift = kb.key_for_char("\n")
    assert not shift and enter.size == pytest.approx((2.25 * U, U))
    assert enter == kb.find("enter") and len(kb.named("enter")) == 2
    assert kb.key_for_char("/")[0].legend == "?\n/"
    assert kb.key_for_char("*") == (kb.named("*")[0], False)  # numpad '*' types it without Shift
    assert kb.key_for_char(" ")[0].size[0] == pytest.approx(6.25 * U)
    assert kb.key_for_char("\t")[0].name == "tab"
    left, right = kb.named("shift")
    assert left.center[0] < right.center[0] and kb.find("shift") == left
    assert kb.find("f1").center[1] > kb.find("space").center[1]  # y points to the back
    assert kb.find("backspace").size == pytest.approx((2 * U, U))


def test_iso_enter_secondary_rect_and_non_ascii_legends():
    iso, ansi = preset("iso-105"), preset("ansi-104")
    enter = iso.key_for_char("\n")[0]
    a = iso.find("a")
    assert relative(enter, a) == pytest.approx((12.125 * U, 0.5 * U))
    assert enter.size == pytest.approx((1.25 * U, 2 * U))
    (sec_center, sec_size) = enter.secondary
    assert sec_size == pytest.approx((1.5 * U, U))
    assert (sec_center[0] - a.center[0], sec_center[1] - a.center[1]) == pytest.approx((12 * U, U))
    # keys after the ISO Enter sit where they do on ANSI
    assert relative(iso.find("delete"), a) == pytest.approx(relative(ansi.find("delete"), ansi.find("a")))
    assert iso.key_for_char("`") == (iso.named("`")[0], False)  # "¬\n`": '¬' is not ASCII, '`' still types
    assert iso.key_for_char("#")[1] is False and iso.key_for_char("@")[0].name == "'"
    assert iso.unsupported_chars("£1¬£") == ["£", "¬"]
    assert_one_line_error(lambda: iso.key_for_char("£"), "cannot type")


def test_rotation_about_rx_ry(tmp_path):
    kb = load_keyboard(write_layout(tmp_path, [["A"], [{"r": 30, "rx": 1, "ry": 2}, "R"], ["S"]]))
    a, r, s = kb.keys
    # KLE: R's centre (1.5, 2.5)u turned 30 deg clockwise on screen about (1, 2) -> (1.183, 2.683)u, y down
    c, sn = math.cos(math.radians(30)), math.sin(math.radians(30))
    kle_r = (1 + 0.5 * c - 0.5 * sn, 2 + 0.5 * sn + 0.5 * c)
    assert relative(r, a) == pytest.approx(((kle_r[0] - 0.5) * U, -(kle_r[1] - 0.5) * U))
    assert r.angle_deg == pytest.approx(-30) and a.angle_deg == 0
    # rotation persists and the next row restarts at rx, one unit "down" in the rotated frame
    assert s.angle_deg == pytest.approx(-30)
    assert relative(s, r) == pytest.approx((-sn * U, -c * U))
    assert kb.field_bounds[3] == pytest.approx(a.center[1] + U / 2)


@pytest.mark.parametrize("name", BUILTIN_NAMES)
def test_builtins_fit_their_cases_and_type_everything(name):
    kb = builtin_keyboard(name.upper())
    assert kb.source == f"builtin:{name}" and name in kb.name
    assert kb.case_size == TABLE_3_CASES[name]
    assert f"{kb.case_size[0]:g} x {kb.case_size[1]:g} mm" in kb.name
    xmin, ymin, xmax, ymax = kb.field_bounds
    width, depth = kb.case_size
    assert min(xmin + width / 2, width / 2 - xmax, ymin + depth / 2, depth / 2 - ymax) >= 3
    assert kb.unsupported_chars(TEXT_CHARS) == []
    assert len(kb.named("shift")) == 2 and kb.named("backspace")
    a, l = reference_keys(kb)
    assert relative(l, a) == pytest.approx((8 * kb.pitch[0], 0))
    assert 0 < kb.hysteresis_mm < kb.actuation_mm < kb.travel_mm
    assert kb.keycap_mm < kb.pitch[0] and 10 <= kb.height_mm <= 30


def test_builtin_specifics():
    counts = {name: len(builtin_keyboard(name).keys) for name in BUILTIN_NAMES}
    assert counts["A"] == counts["C"] == counts["D"] == 104 and counts["B"] == 105 and counts["E"] == 61
    c, d = builtin_keyboard("c"), builtin_keyboard("D")
    assert (c.travel_mm, c.actuation_mm) == (3.5, 1.5)
    xmin, ymin, xmax, ymax = d.field_bounds
    assert (ymin + ymax) / 2 > 10  # deep case: the key field sits toward the back
    for name, pitch, travel in (("laptop-a", 18.0, 1.5), ("laptop-b", 19.0, 1.3)):
        kb = builtin_keyboard(name)
        xmin, ymin, xmax, ymax = kb.field_bounds
        assert kb.pitch == (pitch, pitch) and kb.travel_mm == travel and kb.height_mm < 15
        assert xmax - xmin == pytest.approx(15 * pitch) and (ymin + ymax) / 2 > 20
    assert_one_line_error(lambda: builtin_keyboard("Z"), "'Z'", "laptop-b")


def test_metadata_and_offset(tmp_path):
    meta = {"name": "tiny", "pitch_mm": [18, 17], "case_mm": [100, 60], "field_offset_mm": [5, -3],
            "travel_mm": 3, "actuation_mm": 1.2, "hysteresis_mm": 0.2, "keycap_mm": 14, "height_mm": 20}
    kb = load_keyboard(write_layout(tmp_path, [meta, ["Q", "W"], ["A", {"w": 2}, "Space"]]))
    assert (kb.name, kb.pitch, kb.case_size) == ("tiny", (18, 17), (100, 60))
    assert (kb.travel_mm, kb.actuation_mm, kb.hysteresis_mm) == (3, 1.2, 0.2)
    assert (kb.keycap_mm, kb.height_mm) == (14, 20)
    xmin, ymin, xmax, ymax = kb.field_bounds
    assert ((xmin + xmax) / 2, (ymin + ymax) / 2) == pytest.approx((5, -3))
    assert kb.middle_x == pytest.approx(5)
    assert kb.key_for_char(" ")[0].size == (36, 17)  # a "Space" legend types ' ' at any width
    assert kb.unsupported_chars("qa \n") == ["\n"]


def test_unlabelled_space_must_be_wide_and_bottom(tmp_path):
    kb = load_keyboard(write_layout(tmp_path, [[{"w": 4}, ""], [{"w": 4}, ""], [{"x": 5}, ""]]))
    top, bottom, small = kb.keys
    assert (top.name, top.unshifted) == ("", None)
    assert (bottom.name, bottom.unshifted) == ("space", " ")
    assert small.unshifted is None


def test_an_ortholinear_boards_blank_2u_key_is_its_space_bar(tmp_path):
    """A Planck's bottom row as keyboard-layout-editor's preset has it: its space bar is a blank 2u key
    among 1u ones (and a blank 1u key in the same row stays a key that types nothing)."""
    rows = [["Tab", "Q", "W", "E", "R", "T", "Y", "U", "I", "O", "P", "Back Space"],
            ["Esc", "A", "S", "D", "F", "G", "H", "J", "K", "L", ";", "'"],
            ["Shift", "Z", "X", "C", "V", "B", "N", "M", ",", ".", "/", "Return"],
            ["", "Ctrl", "Alt", "Super", "&dArr;", {"w": 2}, "", "&uArr;", "&larr;", "&darr;", "&uarr;", "&rarr;"]]
    kb = load_keyboard(write_layout(tmp_path, rows))
    space, = kb.key_for_char(" ")[:1]
    assert space.size[0] == pytest.approx(2 * kb.pitch[0]) and space.name == "space"
    assert kb.keys[36].unshifted is None                 # the bottom row's blank 1u key
    assert kb.unsupported_chars("hello world; it's done.\n") == []


def test_a_shallow_keys_actuation_and_hysteresis_follow_its_travel_unless_given(tmp_path):
    """`travel_mm` 1.5 alone was refused ("actuation_mm (2.0) must be less than travel_mm (1.5)": a
    default the file never set), and `actuation_mm` 0.4 alone for the default 0.5 mm hysteresis."""
    home = ["A", "S", "D", "F", "G", "H", "J", "K", "L"]
    shallow = load_keyboard(write_layout(tmp_path, [{"travel_mm": 1.5}, home], "shallow.json"))
    assert (shallow.actuation_mm, shallow.hysteresis_mm) == (0.75, 0.375)
    light = load_keyboard(write_layout(tmp_path, [{"travel_mm": 1.0, "actuation_mm": 0.4}, home], "light.json"))
    assert light.hysteresis_mm == pytest.approx(0.2)
    default = load_keyboard(write_layout(tmp_path, [home], "default.json"))
    assert (default.travel_mm, default.actuation_mm, default.hysteresis_mm) == (4.0, 2.0, 0.5)


def test_an_unlabelled_space_bar_in_a_turned_row_is_its_space_bar(tmp_path):
    """A bottom row turned 8 deg (an Alice-like board's): the blank 6.25u key's right neighbour sat 0.2 mm
    lower than its front edge in the keyboard's frame and read as a key below it, so the board had no
    Space. "Below" is judged in the key's own frame."""
    from layouts import ansi_60_rows
    rows = ansi_60_rows()
    rows[-1] = [{"r": 7.8, "rx": 0, "ry": 4.4, "x": 0.26}, *rows[-1]]
    kb = load_keyboard(write_layout(tmp_path, [{"name": "turned-bottom-row"}, *rows]))
    space = kb.find("space")
    assert space.size[0] == pytest.approx(6.25 * kb.pitch[0]) and space.angle_deg == pytest.approx(-7.8)
    assert kb.unsupported_chars("hello world") == []


def test_legends_are_read_by_their_place_on_the_keycap(tmp_path):
    # As in the public Kinesis Advantage preset: a keypad digit on the front face is not what the key
    # types; names sit in the centre (line 7, or line 1 with a = 5), with HTML line breaks and entities.
    rows = [["U\n\n\n\n7", "&\n7\n\n\nNm Lk", "\n\n\n\n\n\nCaps<br>Lock", "\nEsc"],
            [{"a": 5}, "\n\n\n\n\n\nBack<br>Space", "&larr;", {"a": 4}, "|\n\\\n\n\nInsert"]]
    kb = load_keyboard(write_layout(tmp_path, rows))
    assert [(k.name, k.unshifted, k.shifted) for k in kb.keys] == [
        ("u", "u", "U"), ("7", "7", "&"), ("caps lock", None, None), ("esc", None, None),
        ("backspace", None, None), ("\u2190", None, None), ("\\", "\\", "|")]
    assert kb.keys[0].legend == "U\n\n\n\n7"          # the file's legend, as it was
    assert_one_line_error(lambda: load_keyboard(write_layout(tmp_path, [[{"a": 9}, "A"]])), "'a'", "alignment")


def test_turned_keys_on_top_of_each_other_are_refused_and_turned_neighbours_are_not(tmp_path):
    # A thumb cluster's turned keys are checked as the rest are (they were not: a key laid over 'K'
    # by a hand-made split layout's cluster made every press for 'K' land on Enter).
    assert_one_line_error(lambda: load_keyboard(write_layout(tmp_path, [[{"r": 30}, "A"], [{"y": -1}, "S"]])),
                          "'A' and 'S' lie on top of each other")
    # A key turned 45 degrees beside an upright one, its corner `poke` mm into it: accepted up to the
    # 1 mm allowed; a turned cluster's own rows, edge to edge, too.
    def beside(poke):
        centre = 1 + 2 ** 0.5 / 2 - poke / 19.05            # key units: the corner reaches 1 - poke
        return [["Q"], [{"r": 45, "rx": centre, "ry": 0.5, "x": -0.5, "y": -0.5}, "W"],
                [{"r": 10, "rx": 4, "ry": 0}, "E", "R"], ["D", "F"]]
    kb = load_keyboard(write_layout(tmp_path, beside(0.9)))
    assert [k.name for k in kb.keys] == ["q", "w", "e", "r", "d", "f"]
    assert_one_line_error(lambda: load_keyboard(write_layout(tmp_path, beside(1.5))), "'Q' and 'W' lie on top")


def test_keys_reaching_slightly_into_each_other_meet_halfway(tmp_path):
    # As in the public Apple Wireless sample: half-height arrows, 0.611 u each in a 1.111 u row, reach
    # 2.1 mm into each other (KLE draws its keys inset); they were refused as lying on top of each other.
    rows = [[{"h": 1.111}, "Q", {"h": 0.611}, "\u2191"], [{"y": -0.5, "x": 1, "h": 0.611}, "\u2193"]]
    kb = load_keyboard(write_layout(tmp_path, rows))
    up, down = kb.find("\u2191"), kb.find("\u2193")
    assert up.size[1] == pytest.approx(down.size[1]) == pytest.approx(1.111 / 2 * U, abs=1e-3)
    assert up.center[1] - down.center[1] == pytest.approx(up.size[1], abs=1e-3)      # edge to edge
    assert up.center[0] == down.center[0] and up.size[0] == pytest.approx(U)
    assert kb.find("q").size == pytest.approx((U, 1.111 * U))                        # untouched
    # Deeper than a quarter of the smaller key is still a layout error, not a trim.
    deep = [[{"h": 1.111}, "Q", {"h": 0.9}, "\u2191"], [{"y": -0.5, "x": 1, "h": 0.611}, "\u2193"]]
    assert_one_line_error(lambda: load_keyboard(write_layout(tmp_path, deep)), "lie on top of each other")


def test_right_aligned_front_printed_and_spelled_legends_are_the_keys_own(tmp_path):
    # Apple's keys print their names right-aligned ("delete", "enter" over "return"); stealth keycaps
    # print everything on the front face; Commodore spells "S H I F T" down the keycap; a Symbolics
    # letter sits under a symbol typist does not type. Each read as no key, or as a capital.
    rows = [["\n\n\ndelete", "\n\nenter\nreturn", {"a": 7}, "\n\n\n\nA", {"a": 3}, "\n\n\n\n&nbsp;!\n1&nbsp;",
             {"a": 7}, "S H I F T", {"a": 5}, "&#8743;\nQ", {"a": 4}, "\nL"]]
    kb = load_keyboard(write_layout(tmp_path, rows))
    assert [(k.name, k.unshifted, k.shifted) for k in kb.keys] == [
        ("backspace", None, None), ("enter", "\n", None), ("a", "a", "A"), ("1", "1", "!"),
        ("shift", None, None), ("q", "q", "Q"), ("l", "l", "L")]
    assert kb.unsupported_chars("Qa!1\n") == []


def test_delete_is_the_backspace_only_where_a_layout_has_none(tmp_path):
    pc = load_keyboard(write_layout(tmp_path, [["Backspace", "Delete", "A", "L"]]))
    assert [k.name for k in pc.keys][:2] == ["backspace", "delete"]
    # A Symbolics board has both: Rub Out erases to the left there.
    lisp = load_keyboard(write_layout(tmp_path, [["Delete", "Rub Out", "A", "L"]]))
    assert [k.name for k in lisp.keys][:2] == ["delete", "backspace"]
    assert [k.name for k in load_keyboard(write_layout(tmp_path, [["\u232b", "A"]])).keys] == ["backspace", "a"]


def test_named_keys_labelled_with_symbols_sides_or_arrows_are_those_keys(tmp_path):
    # Layouts users draw label the named keys with their symbols ("⇧", "⏎"), beside the name or alone,
    # with a side ("Left Shift", "RShift"), an arrow ("← Backspace") or KLE's icon font. The
    # Programmer's Keyboard's Shift is '⇧' under a lock's icons. An arrow key alone stays an arrow key, and a name the symbol
    # beside it contradicts ("⇧ Tab") is no key typist knows.
    rows = [["\u21e7 Shift", "Enter \u21b5", "\u21b9 Tab", "\u2190 Backspace", "Right Shift", "RShift", "\u23ce",
             "\u21e7", "\u2190", "\u21e7 Tab", "Caps", '<i class="fa fa-lock"></i>\n\u21e7', "A", "L",
             "<i class='kb kb-Return-2'></i>", "<i class='kb kb-Unicode-BackSpace-DeleteLeft-Big'></i>"]]
    kb = load_keyboard(write_layout(tmp_path, rows))
    assert [k.name for k in kb.keys] == ["shift", "enter", "tab", "backspace", "shift", "shift", "enter", "shift",
                                         "\u2190", "\u21e7 tab", "caps lock", "shift", "a", "l", "enter", "backspace"]
    assert kb.unsupported_chars("A\n\tL") == []


def test_kles_raw_data_and_a_file_with_a_byte_order_mark_read_as_their_json(tmp_path):
    # KLE's "Raw data" box (and its upload) writes the rows without the outer brackets and with bare
    # property names: a layout pasted from there is the same keyboard as its downloaded JSON.
    import json
    import re
    source = KLE_DIR / "ansi-104.json"
    if not source.exists():
        pytest.skip("shared/reference/kle missing")
    rows = json.loads(source.read_text())
    raw = ",\n".join(re.sub(r'"(\w+)":', r"\1:", json.dumps(row, ensure_ascii=False)) for row in rows)
    with pytest.raises(json.JSONDecodeError):
        json.loads(raw)                      # not JSON: bare names, no outer brackets
    (tmp_path / "raw.txt").write_text(raw)
    assert load_keyboard(tmp_path / "raw.txt").keys == load_keyboard(source).keys
    # Names inside legends stay as they are; one row alone is a layout of one row.
    (tmp_path / "one.txt").write_text('{name:"one row"},[{w:2},"x: 1","A",{w:1.5},"L"]')
    kb = load_keyboard(tmp_path / "one.txt")
    assert kb.name == "one row" and [k.name for k in kb.keys] == ["x: 1", "a", "l"]
    assert [k.name for k in load_keyboard(write_layout(tmp_path, ["Q", "A", "L"])).keys] == ["q", "a", "l"]
    # Saved by a Windows editor, with a byte-order mark.
    (tmp_path / "bom.json").write_bytes(b"\xef\xbb\xbf" + source.read_bytes())
    assert load_keyboard(tmp_path / "bom.json").keys == load_keyboard(source).keys
    # Neither JSON nor raw data: the JSON's own error.
    (tmp_path / "bad.txt").write_text('[{w:2}, "A"')
    assert_one_line_error(lambda: load_keyboard(tmp_path / "bad.txt"), "malformed JSON")


def test_a_keypad_key_types_its_digit_as_with_num_lock_on():
    # '7' over 'Home': Num Lock on (as a computer starts), the keypad's 7 types '7' without Shift (with
    # it, a computer gives Home): a stand-in for a dead main-row '7' must not hold Shift.
    kb = builtin_keyboard("A")
    (main, main_shift), (pad, pad_shift) = kb.keys_for_char("7")
    assert not main_shift and not pad_shift and main.center[0] < pad.center[0]
    assert kb.key_for_char(".")[0].center[0] < 100           # the main block's still comes first


def test_a_decal_is_a_printed_label_not_a_key(tmp_path):
    # KLE's 'd': a logo or caption drawn over the case; it takes its room in the row and nothing else.
    kb = load_keyboard(write_layout(tmp_path, [["Q", {"d": True, "w": 3}, "typist", "W"], [{"x": 1}, "A"]]))
    assert [k.name for k in kb.keys] == ["q", "w", "a"]
    assert kb.find("w").center[0] - kb.find("q").center[0] == pytest.approx(4 * 19.05)


def test_reference_keys_need_a_and_l(tmp_path):
    kb = load_keyboard(write_layout(tmp_path, [["Q", "W", "L"]]))
    assert_one_line_error(lambda: reference_keys(kb), "has no 'A' key")
    assert_one_line_error(lambda: kb.find("enter"), "enter")


@pytest.mark.parametrize("data, words", [
    ('[["A", "B",]\n', ("malformed JSON", "line 1")),
    ('[\n  ["A"],\n  ["B" "C"]\n]', ("malformed JSON", "line 3")),
    ({"rows": []}, ("JSON array",)),
    ([["A"], "B"], ("row 2", "not a list")),
    ([["A"], {"name": "late"}], ("metadata object must be the first",)),
    ([[{"w": "2"}, "A"]], ("'w'", "number")),
    ([[{"h": 0}, "A"]], ("'h'", "positive")),
    ([["A", {"r": 10}, "B"]], ("rotation",)),
    ([["A", 3]], ("item 2",)),
    ([{"name": "empty"}], ("no keys",)),
    ([], ("no keys",)),
    ([{"pitch_mm": 0}, ["A"]], ("pitch_mm",)),
    ([{"pitch_mm": [19, -1]}, ["A"]], ("pitch_mm",)),
    ([{"travel_mm": 2, "actuation_mm": 2}, ["A"]], ("actuation_mm", "travel_mm")),
    ([{"actuation_mm": 1, "hysteresis_mm": 1}, ["A"]], ("hysteresis_mm",)),
    ([{"case_mm": [30, 30]}, ["A", "B"]], ("smaller than the key field",)),
    ([{"case_mm": [40, 40], "field_offset_mm": [15, 0]}, ["A"]], ("smaller than the key field",)),
    ([{"name": 5}, ["A"]], ("'name'",)),
    ([{"keycap_mm": 25}, ["A"]], ("keycap_mm",)),
])
def test_bad_files_raise_one_line_errors(tmp_path, data, words):
    path = write_layout(tmp_path, data)
    message = assert_one_line_error(lambda: load_keyboard(path), *words)
    assert str(path) in message


def test_missing_and_unreadable_files(tmp_path):
    assert_one_line_error(lambda: load_keyboard(tmp_path / "nope.json"), "not found", "nope.json")
    assert_one_line_error(lambda: load_keyboard(tmp_path), "cannot read")
    bad = tmp_path / "latin1.json"
    bad.write_bytes(b'[["\xa3"]]')
    assert_one_line_error(lambda: load_keyboard(bad), "cannot read")


def test_fuzzed_layouts_load_or_are_refused_in_one_line(tmp_path):
    """benchmarks/layout_fuzz.py's generators, 40 seeds each: every layout loads or is refused with a
    KeyboardError (one line at the CLI), never another exception; the same seed gives the same layout."""
    import json
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from layout_fuzz import BASES

    from typist.keyboard import KeyboardError, check_reach
    loaded = 0
    for base, make in BASES.items():
        if base == "104" and not (KLE_DIR / "ansi-104.json").exists():
            continue        # (built from the public preset, where it lies beside this checkout)
        assert make(7) == make(7)
        for seed in range(40):
            path = write_layout(tmp_path, make(seed), f"{base}-{seed}.json")
            try:
                check_reach(load_keyboard(path))
                loaded += 1
            except KeyboardError as e:
                assert "\n" not in str(e)
    assert loaded >= 5         # (most are refused: keys on top of each other)
    assert json.loads(write_layout(tmp_path, BASES["60"](1053), "x.json").read_text())[0]["travel_mm"] == 1.9


def test_keys_beyond_the_arms_reach_are_left_out_of_typing_not_the_keyboard(tmp_path):
    """A wide board's far keys (a numpad 340 mm out) were a refusal of the whole keyboard, whatever the
    text; they are left out: a character with a key in reach is typed with it, one without is refused."""
    from typist.keyboard import beyond_reach, check_reach
    from typist.typewriter import TypingError, plan_strokes
    rows = [["Backspace", "_\n-"], [*"ASDFGHJKL", {"x": 13}, "-", "*"]]   # '-' and '*' 340+ mm from A-L's middle
    kb = load_keyboard(write_layout(tmp_path, rows))
    far = beyond_reach(kb)
    assert sorted(kb.keys[i].name for i in far) == ["*", "-"]
    check_reach(kb)                                             # 'A', 'L' and Backspace are in reach
    (dash,) = plan_strokes(kb, "-")
    assert dash.key.index not in far and dash.key.center[1] > kb.find("a").center[1]   # the top row's
    with pytest.raises(TypingError, match="'\\*' is beyond the arms' reach on 'kb': key '\\*' lies 362 mm to the side"):
        plan_strokes(kb, "a*")
