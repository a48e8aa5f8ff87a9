import os

import pytest

# The suite runs as two workers on two cores (`pytest -n 2`): one math thread each. Torch's default, a
# thread per core in each worker, has the workers' threads fight over the cores (tests/test_agents.py:
# 58 s with it, 41 s without, on 2 cores). Set before any test module imports torch.
os.environ.setdefault("OMP_NUM_THREADS", "1")

from typist.drivers.sim import open_sim


@pytest.fixture(autouse=True, scope="session")
def _calibration_files_stay_in_a_temporary_home(tmp_path_factory):
    """Camera calibrations go to $TYPIST_HOME/calibration; tests never write to the user's home."""
    mp = pytest.MonkeyPatch()
    mp.setenv("TYPIST_HOME", str(tmp_path_factory.mktemp("typist_home")))
    yield
    mp.undo()


@pytest.fixture
def sim():
    """open_sim(keyboard, seed) for a test; every scene opened is closed afterwards."""
    opened = []

    def make(keyboard, seed=0, **kw):
        driver, truth = open_sim(keyboard, seed, **kw)
        opened.append(driver)
        return driver, truth

    yield make
    for d in opened:
        d.close()
