"""The CLI's contract: --json prints one object with the documented keys; bad input exits 2 with one
line and no traceback, before anything moves."""
import json
from pathlib import Path

import pytest

import typist.drivers.sim as sim_module
from typist import cli


def run(capsys, *args):
    code = cli.main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def no_robot(monkeypatch):
    """Fail the test if a command gets as far as opening the simulator."""
    def forbidden(*a, **k):
        raise AssertionError("the robot was started")
    monkeypatch.setattr(sim_module, "open_sim", forbidden)


@pytest.mark.parametrize("args, message", [
    (["type", "hi", "--keyboard", "Z"], "unknown keyboard 'Z'"),
    (["type", "hi", "--keyboard-file", "/no/such/file.json"], "not found"),
    (["calibrate", "--keyboard-file", "{bad}"], "malformed JSON"),
    (["calibrate", "--keyboard-file", "{noa}"], "no 'A' key"),
    (["type", "naïve"], "cannot type 'ï'"),
    (["type", "hi", "--policy", "nope"], "unknown policy 'nope'"),
    (["bench", "--trials", "-1"], "--trials must be a positive number"),
    (["bench", "--trials", "many"], "Invalid value for '--trials'"),
    (["type", "hi", "--seed", "-1"], "Invalid value for '--seed'"),     # (was numpy's traceback)
    (["type", "hi", "--yaw-range", "40"], "--yaw-range must be between 0 and 15"),
    (["type", "hi", "--tilt", "20"], "--tilt must be between 0 and 15"),
    (["calibrate", "--keyboard", "laptop-a", "--tilt", "10"], "too thin for the simulator to tilt it 10 deg"),
    (["type", "as", "--keyboard-file", "{too_low}"], "leave no room for 4 mm of travel (height_mm must be at least 8.5)"),
    (["bench", "--keyboard-file", "{too_low}"], "too thin for its keys"),
    (["camera", "--keyboard-file", "{too_low}"], "too thin for its keys"),
    (["type", "hi", "--robot", "thormang3", "--tilt", "5"], "--tilt is the simulator's"),
    (["type", "hi", "--record", "out.avi"], ".mp4"),
    (["type", "hi", "--view", "side"], "--view must be one of overview, head"),     # (without --record too)
    (["type", ""], "nothing to type"),
    (["type", "hi", "--robot", "thormang3"], "needs --key-device"),
    (["type", "hi", "--robot", "marvin"], "--robot must be sim or thormang3"),
    (["calibrate", "--detector", "yolo"], "--detector must be one of opencv, learned"),
    (["dataset", "--out", "frames.txt"], "--out must be a .npz file"),
    (["dataset", "--out", "frames.npz", "--frames", "0"], "--frames must be a positive number"),
    (["train", "--algo", "ppo", "--data", "a.npz", "--val", "b.npz"], "--algo must be one of"),
    (["train", "--algo", "cae", "--data", "/no/such.npz", "--val", "/no/such.npz"], "frames file /no/such.npz not found"),
    (["train", "--algo", "detector"], "needs --data and --val"),
    (["train", "--algo", "hddpg", "--episodes", "0"], "--episodes must be a positive number"),
    (["train", "--algo", "dql", "--config", "/no/such.yaml"], "cannot read config"),
    (["train", "--algo", "dql", "--config", "{bad}"], "cannot read config"),     # (was 7 lines of PyYAML's)
    (["train", "--algo", "ddpg", "--resume", "--out", "/no/such/ddpg.pt"], "no checkpoint"),
    (["train", "--algo", "hddpg", "--episodes", "1"], "models/hddpg.pt exists (a shipped model"),    # (was replaced)
    (["bench", "--chart", "fig.svg"], "--chart needs a .png file name"),
    (["bench", "--chart", "/no/such/folder/fig8.png"], "--chart: the folder '/no/such/folder' does not exist"),
    (["bench", "--chart", "/proc/fig8.png"], "--chart: cannot write '/proc/fig8.png'"),
    (["bench", "--closed-loop", "maybe"], "--closed-loop takes on or off"),
    (["type", "hi", "--retries", "9"], "--retries must be between 0 and 5"),
    # hostile and odd input (docs/faults.md)
    (["calibrate", "--keyboard-file", "{huge}"], "a keyboard layout is at most 2 MB"),
    (["calibrate", "--keyboard-file", "{nested}"], "nested too deeply"),
    (["calibrate", "--keyboard-file", "{nan}"], "must be a positive number, not nan"),
    (["calibrate", "--keyboard-file", "{inf}"], "must be a number, not inf"),
    (["calibrate", "--keyboard-file", "{negative}"], "must be a positive number, not -1"),
    (["calibrate", "--keyboard-file", "{two_a}"], "has 2 'A' keys"),
    (["calibrate", "--keyboard-file", "{stacked}"], "lie on top of each other"),
    (["type", "hi", "--keyboard-file", "{wide}"], "the arms reach keys up to 320 mm"),
    (["type", "hi", "--keyboard-file", "{no_backspace}"], "has no Backspace key"),
    (["type", "a\x00b"], "cannot type '\\x00'"),
    (["type", "a\x1b[31mb"], "cannot type '\\x1b'"),
    (["type", "a" * 100_001], "typist types at most 100000"),
    (["type", "hi", "--record", "/proc/typist/x.mp4"], "--record"),
    (["type", "hi", "--record", "/proc/x.mp4"], "cannot write"),
    (["type", "hi", "--fault", "bump@x"], "is not a fault"),
    (["type", "hi", "--fault", "lose@7"], "past the end"),
    (["bench", "--fault", "dead:nokey"], "has no key 'nokey'"),
    (["type", "hi", "--continue", "a much longer text than hi"], "--continue must be"),
    (["type", "a\\qb", "--escapes"], "TEXT has \\q at character 2"),     # (was typed as it stood)
    (["type", "ab\\", "--escapes"], "TEXT has a lone \\ at its end"),
    (["type", "-5 apples"], "a TEXT that starts with '-' goes after '--'"),     # (was "No such option: -5")
])
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, no_robot, args, message):
    bad = tmp_path / "bad.json"
    bad.write_text('[["Q", "W",]')
    noa = tmp_path / "noa.json"
    noa.write_text('[["Q", "W", "E"], ["S", "D"]]')
    home = '"A", "S", "D", "F", "G", "H", "J", "K", "L"'
    files = {"huge": "[" + ", ".join(['["Q", "W", "E", "R", "T", "Y"]'] * 100_000) + "]",
             "nested": "[" * 100_000 + "]" * 100_000,
             "nan": f'[[{{"w": NaN}}, {home}]]', "inf": f'[[{{"x": Infinity}}, {home}]]',
             "negative": f'[[{{"w": -1}}, {home}]]', "two_a": f'[[{home}, "A"]]',
             "stacked": '[["A", {"x": -1}, "S", "D", "F", "G", "H", "J", "K", "L"]]',
             "wide": '[["A", "S", "D", "F", {"x": 60}, "G", "H", "J", "K", "L"]]',
             "no_backspace": f'[["Y", "U", "I"], [{home}]]',
             "too_low": f'[{{"height_mm": 8}}, ["Backspace"], [{home}]]'}
    paths = {}
    for name, text in files.items():
        paths[name] = tmp_path / f"{name}.json"
        paths[name].write_text(text)
    args = [a.format(bad=bad, noa=noa, **paths) for a in args]
    code, out, err = run(capsys, *args)
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], err
    assert "Traceback" not in err and out == ""


def test_type_json_contract(capsys):
    code, out, err = run(capsys, "type", "Hi!", "--keyboard", "E", "--seed", "4", "--json")
    assert code == 0, err
    payload = json.loads(out)
    assert set(payload) >= {"text", "typed", "exact", "keystrokes", "wrong_keystrokes", "corrections",
                            "sim_seconds", "wpm", "keyboard", "seed"}
    assert payload["typed"] == "Hi!" and payload["exact"] is True and payload["seed"] == 4
    assert payload["policy"] == "scripted" and payload["reference_success"] is True and payload["retries"] == 0
    assert out.count("\n") == 1


def test_calibrate_json_contract(capsys):
    code, out, err = run(capsys, "calibrate", "--keyboard", "laptop-b", "--json", "--seed", "1", "--policy", "scripted")
    assert code == 0, err
    payload = json.loads(out)
    assert payload["success"] is True
    assert payload["pressed"] == {"left": "a", "right": "l"}
    assert set(payload["error_mm"]) == {"left", "right"} and set(payload["frame_error"]) == {"mm", "deg"}
    assert payload["policy"] == "scripted" and payload["seed"] == 1
    assert payload["success_after_retries"] is True and payload["retries"] == 0 and payload["closed_loop"] is True
    cam = payload["camera"]
    assert cam["points"] >= 12 and cam["rms_px"] < 1.5 and cam["error_mm"] < 2.0   # a camera as drawn: found so
    assert abs(payload["table_z_m"] + 0.16) < 0.001
    assert payload["reason"] is None


def test_calibrate_report_reads_at_80_columns(capsys, monkeypatch):
    """The human report: its title on lines of its own (a table's title wraps at the table's width)
    and no figure broken over two lines."""
    monkeypatch.setenv("COLUMNS", "80")
    code, out, err = run(capsys, "calibrate", "--keyboard", "laptop-b", "--seed", "1", "--policy", "scripted")
    assert code == 0, err
    lines = out.splitlines()
    assert max(map(len, lines)) <= 80
    assert any(line.startswith("calibration on Keyboard laptop-b") for line in lines), out
    assert "seed 1, policy scripted, detector opencv" in lines, out
    assert any(line.startswith("camera error: ") and "truth" in line for line in lines), out


def test_camera_command_measures_and_keeps_the_calibration(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("TYPIST_HOME", str(tmp_path))
    code, out, err = run(capsys, "camera", "--randomize", "--seed", "3", "--json")
    assert code == 0, err
    payload = json.loads(out)
    assert payload["setup"] == "sim-seed3-randomized" and payload["file"].startswith(str(tmp_path))
    assert payload["offset_mm"] > 3 and payload["error_mm"] < 2.5 and payload["error_deg"] < 0.5
    code, out, err = run(capsys, "calibrate", "--randomize", "--seed", "3", "--policy", "scripted", "--json")
    assert code == 0 and json.loads(out)["camera"]["offset_mm"] == payload["offset_mm"]    # reused


def test_bench_json_contract(capsys):
    code, out, err = run(capsys, "bench", "--keyboard", "E", "--trials", "2", "--json", "--seed", "7",
                         "--policy", "scripted")
    assert code == 0, err
    payload = json.loads(out)
    (row,) = payload["rows"]
    assert row["keyboard"] == "E" and row["policy"] == "scripted" and row["trials"] == 2
    assert 0 <= row["success_rate"] <= 1 and row["mean_error_mm"] >= 0
    assert row["seeds"] == [7, 8] and payload["seed"] == 7
    assert row["detector"] == "opencv" and payload["paper"]["simulation_average"]["hddpg"] == 0.9614
    assert row["camera_calibration"] is True and row["closed_loop"] is True
    assert row["camera_error_mm"] < 2.0 and row["success_after_retries"] >= row["success_rate"]
    assert "row 1/1" not in err         # --json to a pipe or file: stderr stays clean
    from typist.scaleout import usable_cores
    assert payload["jobs"] == min(usable_cores(), 2)    # by default a process per core, no more than the trials


def test_bench_compares_policies_with_the_paper_and_draws_fig_8(capsys, tmp_path):
    chart = tmp_path / "fig8.png"
    code, out, err = run(capsys, "bench", "--keyboard", "A", "--trials", "1", "--policy", "hddpg",
                         "--policy", "scripted", "--chart", str(chart))
    assert code == 0, err
    assert "(paper)" in out and "92.00%" in out and "96.14%" in out       # Table 4's A, Fig. 8's average
    # a line per finished row on stderr, so a bench logged to a file is not silent until its end
    lines = [line for line in err.splitlines() if line.startswith("row ")]
    assert [line.split(":")[0] for line in lines] == ["row 1/2 A / hddpg / hybrid", "row 2/2 A / scripted / opencv"]
    assert all(" first press, " in line and line.endswith(" s so far") for line in lines)
    assert chart.stat().st_size > 5_000


def test_a_chart_that_cannot_be_written_after_a_bench_costs_a_warning_not_its_rows(capsys, monkeypatch, tmp_path):
    """--chart is checked before the first trial; should writing it still fail after them (a disk
    filled up meanwhile), the rows an hour measured are printed all the same."""
    import typist.bench as bench

    def row(kb, label, policy, trials, seed, *args, **kwargs):
        return bench.BenchRow(label, policy, "opencv", trials, trials, [0.5] * trials, 0, 1.0, 2.0,
                              (seed, seed + trials - 1))

    def full(rows, path, title=""):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(bench, "bench_row", row)
    monkeypatch.setattr(bench, "bench_chart", full)
    code, out, err = run(capsys, "bench", "--keyboard", "A", "--trials", "2", "--policy", "scripted",
                         "--jobs", "1", "--chart", str(tmp_path / "fig8.png"), "--json")
    assert code == 0, err
    payload = json.loads(out)
    assert payload["chart"] is None and [r["successes"] for r in payload["rows"]] == [2]
    assert "warning: chart not written" in err and "No space left" in err and "Traceback" not in err


def test_a_calibration_store_that_cannot_be_written(capsys, monkeypatch, tmp_path):
    """TYPIST_HOME on a file: `type` still types (the store costs the next run a calibration, and says
    so in one warning); `camera`, whose job is the store, refuses before anything moves."""
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    monkeypatch.setenv("TYPIST_HOME", str(blocked))
    code, out, err = run(capsys, "type", "hi", "--keyboard", "E", "--json")
    assert code == 0 and json.loads(out)["exact"], err
    assert "warning: camera calibration not kept for the next run: cannot write" in err and "Traceback" not in err
    code, out, err = run(capsys, "camera", "--keyboard", "E")
    assert code == 2 and err.startswith("error: the camera's calibration could not be kept: cannot write"), err


def test_version_and_bare_typist_show_what_they_should(capsys, no_robot):
    from typist import __version__
    assert run(capsys, "--version")[:2] == (0, f"typist {__version__}\n")
    code, out, err = run(capsys)
    # the help, line by line (it had been flattened into one "error: Usage: ..." line)
    assert code == 2 and "Commands:" in err.splitlines() and not err.startswith("error")


@pytest.mark.parametrize("command", ["type", "calibrate", "bench", "train"])
def test_help_is_readable_at_80_columns(capsys, monkeypatch, no_robot, command):
    monkeypatch.setenv("COLUMNS", "80")
    code, out, err = run(capsys, command, "--help")
    assert code == 0, err
    assert max(map(len, out.splitlines())) <= 80 and "…" not in out
    assert "--seed" in out and "Show this message and exit." in out


def test_keyboards_lists_each_once_within_80_columns(capsys):
    code, out, err = run(capsys, "keyboards")
    assert code == 0, err
    assert max(map(len, out.splitlines())) <= 80 and "…" not in out
    assert "full-size ANSI, low profile" in out and "Keyboard C (" not in out    # the kind, not the title again


def test_keyboards_inspects_one_layout_before_any_robot_moves(capsys, tmp_path):
    """`typist keyboards --keyboard-file F`: what typist reads in a layout (named keys, what it cannot
    type and why), exit 0 where calibrate and type take it, 1 with each reason where they do not (the
    public ErgoDox preset's thumb keys are unlabelled: no Space, Enter or Backspace), 2 for a file it
    cannot read."""
    from layouts import ansi_60_rows, write_layout
    code, out, err = run(capsys, "keyboards", "--keyboard-file", str(write_layout(tmp_path, ansi_60_rows())), "--json")
    report = json.loads(out)
    assert code == 0 and report["usable"] and report["problems"] == [] and report["keys"] == 61
    assert report["named_keys"] == {"space": 1, "enter": 1, "tab": 1, "backspace": 1, "shift": 2, "caps lock": 1}
    assert report["cannot_type"] == ""
    # Shift on the left only, no Caps Lock: the left hand's far keys' capitals and symbols cannot be typed
    # (the right hand reaches across for those nearer the middle), and it says why.
    rows = ansi_60_rows()
    rows[2][1] = "Ctrl"
    rows[3][-1] = "Menu"
    code, out, err = run(capsys, "keyboards", "--keyboard-file", str(write_layout(tmp_path, rows)))
    assert code == 0, err
    assert "cannot type ! @ A Q S W Z ~: it needs a Shift key on the other arm's side of 'kb'" in out
    thumbs = [["Q", "W", "E"], ["A", "S", "D", {"x": 5}, "L"], [{"h": 2}, "", {"h": 2}, ""]]
    code, out, err = run(capsys, "keyboards", "--keyboard-file", str(write_layout(tmp_path, thumbs, "thumbs.json")),
                         "--json")
    report = json.loads(out)
    assert code == 1 and not report["usable"] and " " in report["cannot_type"] and "\n" in report["cannot_type"]
    assert any("no Backspace" in p for p in report["problems"])
    code, out, err = run(capsys, "keyboards", "--keyboard-file", str(tmp_path / "missing.json"))
    assert code == 2 and "keyboard file not found" in err


def test_bench_tables_fit_80_columns_and_never_cut_a_name():
    from rich.console import Console
    from typist.bench import comparison_table, rows_table
    rows = [{"keyboard": kb, "policy": pol, "detector": "hybrid", "camera_calibration": pol != "hddpg-td3",
             "closed_loop": True, "trials": 60, "success_rate": 0.9833, "success_after_retries": 1.0,
             "mean_error_mm": 1.234, "max_error_mm": 12.345, "camera_error_mm": 0.53, "camera_error_deg": 0.044,
             "misses": 12, "seconds": 1234.5}
            for kb in ("laptop-b", "A", "/work/shared/reference/kle/iso-105.json", "my/A.json", "x/b.json",
                       "y/b.json") for pol in ("hddpg", "ddpg", "dql", "hddpg-td3", "scripted")]
    console = Console(width=80, record=True)
    console.print(rows_table(rows, "bench"))
    console.print(comparison_table(rows))
    text = console.export_text()
    assert max(map(len, text.splitlines())) <= 80 and "…" not in text
    for word in ("laptop-b", "hddpg-td3", "-camera", "98.3%", "100.0%", "12.35", "0.53/0.044", "1234", "92.85%",
                 " iso-105 ", " my/A ", " x/b ", " y/b "):    # a file by its name, and folders where it is taken
        assert word in text, word
    assert "reference/kle" not in text and ".json" not in text
    assert "retries" in text and "retried" not in text     # success after retries, not "every trial retried"


def calibrate_with_models_from(capsys, monkeypatch, models_dir, policy):
    """`typist calibrate --policy POLICY` with the model files read from `models_dir`."""
    import typist.model_files as model_files
    from typist.policies import get_policy
    monkeypatch.setattr(model_files, "MODELS_DIR", models_dir)
    get_policy.cache_clear()
    try:
        return run(capsys, "calibrate", "--policy", policy)
    finally:
        get_policy.cache_clear()


def test_missing_policy_model_is_a_clear_error_before_moving(capsys, monkeypatch, tmp_path, no_robot):
    code, out, err = calibrate_with_models_from(capsys, monkeypatch, tmp_path, "ddpg")
    assert code == 2
    assert "model file" in err and "not found" in err and "typist train --algo ddpg" in err
    assert len([line for line in err.splitlines() if line.strip()]) == 1


def test_calibrate_with_the_shipped_hddpg(capsys):
    """The default policy is the trained HDDPG; these seeds are the first three of the bench's row."""
    for seed in (0, 1, 2):
        code, out, err = run(capsys, "calibrate", "--keyboard", "C", "--json", "--seed", str(seed))
        payload = json.loads(out)
        assert payload["policy"] == "hddpg" and payload["detector"] == "hybrid"
        assert code == 0 and payload["success"] and payload["pressed"] == {"left": "a", "right": "l"}, payload
        # A key frame good enough to type with (with the learned box alone it was 9 mm / 4 degrees off).
        assert payload["frame_error"]["mm"] < 5 and payload["frame_error"]["deg"] < 1, payload


def test_record_writes_a_video_that_ends_on_all_that_was_typed(capsys, tmp_path, monkeypatch):
    """The video's last second shows the whole text: the last keystroke arrives after the last frame the
    control ticks drew (the video ended on 'Hi ther')."""
    from typist.recording import VideoRecorder
    captions = []
    drawn = VideoRecorder._captioned
    monkeypatch.setattr(VideoRecorder, "_captioned", staticmethod(lambda frame, text: captions.append(text) or
                                                                   drawn(frame, text)))
    video = tmp_path / "run.mp4"
    code, out, err = run(capsys, "type", "ok", "--keyboard", "E", "--record", str(video), "--json")
    assert code == 0, err
    assert video.stat().st_size > 10_000
    assert captions[-30:] == ["ok"] * 30


def test_escapes_read_newline_tab_and_backslash_once():
    assert cli._unescape(r"a\\nb\tc\n") == "a\\nb\tc\n"      # \\n is a backslash, then n


def test_the_typing_line_counts_what_is_left_and_what_a_continued_text_erases():
    assert cli._typing_line("", "hello") == "typing 5 characters"
    assert cli._typing_line("hell", "hello") == "typing 1 character"
    # a stopped run's text that parts from TEXT: its last 2 characters go, then 3 are typed
    assert cli._typing_line("hexy", "hello") == "typing 3 characters after erasing 2 characters that differ from TEXT"


def test_text_from_standard_input(capsys, monkeypatch):
    import io
    def stdin(data: bytes):
        monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(data)))
    stdin(b"\xef\xbb\xbfa\tb\r\n")      # a Windows file: a BOM, CRLF
    code, out, err = run(capsys, "type", "-", "--keyboard", "C", "--json")
    assert code == 0, err
    assert json.loads(out)["typed"] == "a\tb\n"
    stdin(b"h\xffi")      # (was "cannot type '\udcff'")
    code, out, err = run(capsys, "type", "-", "--keyboard", "C")
    assert code == 2 and err == "error: standard input is not UTF-8 text (byte 0xff at 1)\n", err


def test_a_keyboard_up_on_its_feet(capsys, monkeypatch):
    """`--tilt` stands the simulated keyboard on its feet; the robot is not told."""
    import typist.drivers.sim as sim_module
    tilts, open_sim = [], sim_module.open_sim
    monkeypatch.setattr(sim_module, "open_sim", lambda *a, **kw: (tilts.append(kw.get("tilt_deg")), open_sim(*a, **kw))[1])
    code, out, err = run(capsys, "type", "5 b", "--keyboard", "A", "--tilt", "8", "--json")
    assert code == 0, err
    assert json.loads(out)["typed"] == "5 b" and tilts == [8.0]


def test_a_missing_detector_model_says_how_to_train_one(capsys, monkeypatch, no_robot):
    from typist import calibrate
    from typist.perception.detector import Detector
    monkeypatch.setattr(Detector, "default_file", "no-such-detector.pt")
    calibrate.learned_detector.cache_clear()
    try:
        code, out, err = run(capsys, "calibrate", "--detector", "learned", "--policy", "scripted")
    finally:
        calibrate.learned_detector.cache_clear()
    assert code == 2 and out == ""
    assert "no-such-detector.pt not found; train one with `typist train --algo detector`" in err


@pytest.mark.parametrize("content", [b"PK\x03\x04 truncated", "pickle"])
def test_a_truncated_or_code_carrying_model_file_is_refused(capsys, monkeypatch, tmp_path, no_robot, content):
    """A model file is read with torch.load(weights_only=True): a truncated one, or one whose pickle
    would run code, is one line and exit 2, and the code never runs."""
    import os
    import pickle
    ran = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {ran}",))
    for name in ("hddpg.pt", "detector.pt"):
        (tmp_path / name).write_bytes(pickle.dumps(Payload()) if content == "pickle" else content)
    code, out, err = calibrate_with_models_from(capsys, monkeypatch, tmp_path, "hddpg")
    assert code == 2 and "is not a typist model" in err, err
    assert len([line for line in err.splitlines() if line.strip()]) == 1
    assert not ran.exists()


def test_a_chart_that_cannot_be_drawn_after_training_costs_a_warning_not_the_run(capsys, monkeypatch, tmp_path):
    """`typist train` draws its curves after the model is saved: a failure there (it was a StopIteration
    in a folder of many logs) warns in one line, and the summary and exit code are the run's."""
    import typist.learning.plots as plots
    import typist.learning.train as train

    def trained(algo, episodes, seed, out, *args, **kwargs):
        return train.TrainResult(algo, episodes, 1.0, {"episode": 1, "success_rate": 0.5}, None, [], {})

    def broken(folder, **kwargs):
        raise StopIteration
    monkeypatch.setattr(train, "train", trained)
    monkeypatch.setattr(plots, "plot_training", broken)
    code, out, err = run(capsys, "train", "--algo", "hddpg", "--episodes", "1", "--out", str(tmp_path / "h.pt"),
                         "--json")
    assert code == 0, err
    payload = json.loads(out)
    assert payload["episodes"] == 1 and payload["plots"] == [] and payload["best"]["success_rate"] == 0.5
    assert "warning: training curves not drawn" in err and "Traceback" not in err


def test_train_says_when_its_final_test_starts_and_what_it_took(capsys, monkeypatch, tmp_path):
    """The final test (112 fresh scenes, then the true-key ceiling on them) outlasts a short run's
    training by minutes: typist says it is testing, how to skip it, and reports both times."""
    import typist.learning.plots as plots
    import typist.learning.train as train

    def trained(algo, episodes, seed, out, *args, on_test_start=None, **kwargs):
        on_test_start(112)
        return train.TrainResult(algo, episodes, 2.0, {"episode": 1, "success_rate": 0.5}, None, [],
                                 {"scenes": 112, "success_rate": 0.25, "wall_s": 321.0})
    monkeypatch.setattr(train, "train", trained)
    monkeypatch.setattr(plots, "plot_training", lambda folder, prefix="": [])
    code, out, err = run(capsys, "train", "--algo", "hddpg", "--episodes", "1", "--out", str(tmp_path / "h.pt"))
    assert code == 0, err
    assert "testing the kept weights on 112 fresh scenes" in err and "test_per_keyboard: 0" in err
    assert "--jobs N" in err
    assert "training 2.0 s, testing 321.0 s" in " ".join(out.split()) and "25.0%" in out


def test_train_replaces_a_model_in_models_only_with_force(capsys, monkeypatch, tmp_path):
    """`typist train --algo hddpg` wrote over the shipped hddpg.pt (which `calibrate` loads) and the logs
    its card cites: a file already in models/ is refused (exit 2, the file untouched), replaced with
    --force; elsewhere --out writes freely."""
    import typist.learning.plots as plots
    import typist.learning.train as train
    import typist.model_files as model_files

    def trained(algo, episodes, seed, out, *args, **kwargs):
        Path(out).write_text("new")
        return train.TrainResult(algo, episodes, 1.0, {"episode": 1, "success_rate": 0.5}, None, [], {})
    monkeypatch.setattr(train, "train", trained)
    drawn = []
    monkeypatch.setattr(plots, "plot_training", lambda folder, prefix="": drawn.append((folder, prefix)) or [])
    models = tmp_path / "models"
    models.mkdir()
    monkeypatch.setattr(model_files, "MODELS_DIR", models)
    shipped = models / "hddpg.pt"
    shipped.write_text("shipped")
    (models / "hddpg.md").write_text("the card")
    code, out, err = run(capsys, "train", "--algo", "hddpg", "--episodes", "1")
    assert code == 2 and "hddpg.pt exists (a shipped model" in err and "--force" in err
    assert shipped.read_text() == "shipped"
    code, out, err = run(capsys, "train", "--algo", "hddpg", "--episodes", "1", "--force", "--json")
    assert code == 0, err
    assert shipped.read_text() == "new"
    elsewhere = tmp_path / "mine.pt"
    elsewhere.write_text("mine")
    code, out, err = run(capsys, "train", "--algo", "hddpg", "--episodes", "1", "--out", str(elsewhere), "--json")
    assert code == 0, err
    assert elsewhere.read_text() == "new"
    # The figures the cards cite (models/training_*.png) are redrawn for a shipped model only: a new
    # model in models/ drew over them; it draws its own, mine_training_*.png.
    code, out, err = run(capsys, "train", "--algo", "hddpg", "--episodes", "1", "--out", str(models / "mine.pt"),
                         "--json")
    assert code == 0, err
    assert [prefix for _, prefix in drawn] == ["", "", "mine_"]


def test_a_dry_run_rehearses_calibration_and_presses_nothing(capsys, monkeypatch):
    """--dry-run-mm (the first run on hardware): calibration's motions with targets under the floor lifted
    onto it (they used to stop the rehearsal: 'target is 1 mm below the dry-run floor'). It runs through,
    exits 0, and the simulator's true fingertips never came within the floor of the true key tops; `type`
    ends after the rehearsal with nothing typed and says so."""
    opened = sim_module.open_sim
    lowest = []

    def watched(keyboard, *args, **kwargs):
        driver, truth = opened(keyboard, *args, **kwargs)
        tops = truth.table_z + keyboard.height_mm / 1000
        driver.add_tick_hook(lambda d: lowest.append(min(t[2] for t in truth.tips().values()) - tops))
        return driver, truth
    monkeypatch.setattr(sim_module, "open_sim", watched)
    code, out, err = run(capsys, "calibrate", "--keyboard", "E", "--seed", "2", "--policy", "scripted",
                         "--dry-run-mm", "25", "--json")
    assert code == 0, err
    payload = json.loads(out)
    assert payload["dry_run"]["registered"] == [] and payload["pressed"] == {"left": None, "right": None}
    assert payload["dry_run"]["lowest_mm"] >= 25 - 0.05 and payload["safety"]["violations"] == 0
    assert lowest and min(lowest) * 1000 > 24.0        # the truth: no fingertip near a key
    lowest.clear()
    code, out, err = run(capsys, "type", "hi", "--keyboard", "E", "--seed", "2", "--dry-run-mm", "25")
    assert code == 0, err
    assert "typed: ''" in out and "dry run: the fingertips stayed at least 25 mm over the key tops" in out
    assert "nothing was typed" in out and min(lowest) * 1000 > 24.0


def test_a_dry_run_that_registers_a_key_fails(capsys, monkeypatch):
    """A dry run whose floor did not keep the fingers off the keys (here the robot believes the table
    20 mm lower than it is) says which key registered and exits 1."""
    opened = sim_module.open_sim

    def low_belief(*args, **kwargs):
        driver, truth = opened(*args, **kwargs)
        driver.table_z -= 0.020
        return driver, truth
    monkeypatch.setattr(sim_module, "open_sim", low_belief)
    code, out, err = run(capsys, "calibrate", "--keyboard", "E", "--seed", "2", "--policy", "scripted",
                         "--dry-run-mm", "5", "--no-camera-calibration")
    assert code == 1
    assert "registered although the fingertips stayed 5 mm over the key tops" in out


@pytest.mark.parametrize("device, message", [
    ("/dev/input/event99", "cannot read the keyboard at /dev/input/event99 (No such file or directory); its "
                           "input device is listed by `ls -l /dev/input/by-id/`, and reading it needs the 'input' group"),
    ("/dev/input/event1", "/dev/input/event1 (Power Button) is not a keyboard: it has no A and L keys; its input "
                          "device is listed by `ls -l /dev/input/by-id/`"),
])
def test_a_keyboard_device_that_cannot_be_read_is_one_line_before_the_robot_is_reached(capsys, monkeypatch,
                                                                                        device, message):
    """--key-device names the keyboard's input device: one that is not there, or is no keyboard (it would
    report none of the presses), is said as such (it was 'cannot reach the robot: ...'), before any ROS
    connection."""
    import sys
    import types
    fake = types.ModuleType("evdev")
    fake.ecodes = types.SimpleNamespace(EV_KEY=1, KEY_A=30, KEY_L=38, KEY_POWER=116)

    class PowerButton:
        name = "Power Button"

        def __init__(self, path):
            if path.endswith("99"):
                raise FileNotFoundError(2, "No such file or directory", path)

        def capabilities(self):
            return {1: [116]}
    fake.InputDevice = PowerButton
    monkeypatch.setitem(sys.modules, "evdev", fake)
    import typist.drivers.ros.bus as bus

    def no_ros(*args, **kwargs):
        raise AssertionError("the robot was reached")
    monkeypatch.setattr(bus, "RospyBus", no_ros)
    code, out, err = run(capsys, "type", "hi", "--robot", "thormang3", "--key-device", device)
    assert code == 2
    assert err.strip() == f"error: {message}"
