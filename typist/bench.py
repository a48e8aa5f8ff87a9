"""The calibration benchmark: trials of pressing 'A' and 'L' on seeded scenes, per keyboard and policy.

Trial i of a row uses scene seed `seed + i`, so any row can be rerun alone. Success is the paper's
(DESIGN.md); the press error is measured against the simulator's ground truth.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .calibrate import calibrate
from .drivers import sim
from .keyboard import Keyboard
from .kinematics import IKError
from .perception.keyboard_detector import DetectionError
from .policies import get_policy
from .scoring import press_errors_mm


@dataclass
class BenchRow:
    keyboard: str
    policy: str
    detector: str
    trials: int
    successes: int
    errors_mm: list[float]
    misses: int                 # reference presses that registered no key
    seconds: float              # wall time of the row
    sim_seconds: float          # simulated time of all its calibrations
    seeds: tuple[int, int]      # first and last scene seed

    def as_dict(self) -> dict:
        errs = np.array(self.errors_mm) if self.errors_mm else np.array([np.nan])
        return {
            "keyboard": self.keyboard, "policy": self.policy, "detector": self.detector, "trials": self.trials,
            "success_rate": round(self.successes / self.trials, 4) if self.trials else None,
            "mean_error_mm": None if np.isnan(errs).all() else round(float(np.nanmean(errs)), 3),
            "max_error_mm": None if np.isnan(errs).all() else round(float(np.nanmax(errs)), 3),
            "successes": self.successes, "misses": self.misses,
            "seconds": round(self.seconds, 2), "sim_seconds": round(self.sim_seconds, 2),
            "seeds": list(self.seeds),
        }


def run_trial(keyboard: Keyboard, policy_name: str, seed: int, yaw_range_deg: float = 5.0,
              detector: str = "opencv", randomize: bool = False):
    """One calibration on a fresh scene; returns (success, per-arm errors, sim seconds). A keyboard
    the camera could not find, or keys the arms could not reach, is a failed trial (no presses)."""
    driver, truth = sim.open_sim(keyboard, seed, yaw_range_deg, randomize=randomize)
    try:
        cal = calibrate(driver, keyboard, get_policy(policy_name), detector)
        return cal.success, press_errors_mm(cal, truth, keyboard), cal.sim_seconds
    except (DetectionError, IKError):
        return False, {"left": None, "right": None}, driver.time()
    finally:
        driver.close()


def bench_row(keyboard: Keyboard, label: str, policy_name: str, trials: int, seed: int,
              yaw_range_deg: float = 5.0, on_trial=None, pool=None, detector: str = "opencv",
              randomize: bool = False) -> BenchRow:
    """One row: `trials` calibrations on seeds seed..seed+trials-1, in `pool` (an executor) if given.
    Results are gathered in seed order, so a row is the same however many processes ran it."""
    start = time.perf_counter()
    successes, errors, misses, sim_total = 0, [], 0, 0.0
    args = [(keyboard, policy_name, seed + i, yaw_range_deg, detector, randomize) for i in range(trials)]
    results = (pool.map(run_trial, *zip(*args)) if pool is not None else (run_trial(*a) for a in args))
    for ok, errs, sim_s in results:
        successes += ok
        sim_total += sim_s
        for e in errs.values():
            if e is None:
                misses += 1
            else:
                errors.append(e)
        if on_trial:
            on_trial()
    return BenchRow(label, policy_name, detector, trials, successes, errors, misses, time.perf_counter() - start, sim_total,
                    (seed, seed + trials - 1))
