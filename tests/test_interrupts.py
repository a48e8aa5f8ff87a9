"""A real signal to a real `typist type` process mid-text: the arms lift and go home, the report still
comes out with what the computer received, and the exit code says which signal (130 / 143). A later
run continues the text from there."""
import ast
import json
import signal
import subprocess
import sys
import time

import pytest

# Long enough that a signal 3-4 s into typing comes mid-text on an idle machine too: three pangrams were
# typed whole in 4.0 s of wall time once typing got faster (76 WPM), and the signal came after the end.
TEXT = "the quick brown fox jumps over the lazy dog " * 8


def start(*args):
    return subprocess.Popen([sys.executable, "-m", "typist.cli", "type", TEXT, "--keyboard", "E", "--seed", "1", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_typing(proc):
    for line in proc.stderr:
        if "typing" in line:
            return
    pytest.fail("typist never started typing")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_mid_text_lifts_the_arms_and_reports(sig, code):
    proc = start()
    wait_for_typing(proc)
    time.sleep(3.0)                         # some characters typed
    proc.send_signal(sig)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == code, out
    typed = next(line for line in out.splitlines() if line.startswith("typed: "))[len("typed: "):]
    typed = ast.literal_eval(typed)         # repr() of the text, as printed
    assert TEXT.startswith(typed) and 0 < len(typed) < len(TEXT), typed
    assert f"interrupted by {signal.Signals(sig).name}; arms home" in out


def test_json_still_comes_out_and_a_later_run_continues_the_text():
    proc = start("--json")
    wait_for_typing(proc)
    time.sleep(4.0)         # some characters typed (2 s typed none on a machine busy with two trainings)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130
    run = json.loads(out)
    assert run["stopped"] == "interrupted by SIGINT" and run["arms"] == "home" and not run["exact"]
    assert TEXT.startswith(run["typed"]) and run["typed"]
    rest = subprocess.run([sys.executable, "-m", "typist.cli", "type", TEXT, "--keyboard", "E", "--seed", "1",
                           "--json", "--continue", run["typed"]], capture_output=True, text=True, timeout=600)
    assert rest.returncode == 0, rest.stderr
    done = json.loads(rest.stdout)
    assert done["typed"] == TEXT and done["exact"] and done["corrections"] == 0
