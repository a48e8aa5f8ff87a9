"""The calibration benchmark: trials of pressing 'A' and 'L' on seeded scenes, per keyboard and policy.

Trial i of a row uses scene seed `seed + i`, so any row can be rerun alone. Success is the paper's
(DESIGN.md); the press error is measured against the simulator's ground truth.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .calibrate import calibrate
from .colours import colours_for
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


# The paper's figures (Fig. 8 gives only the simulation averages in numbers; Table 4 the real robot's
# per object, its "DRL" column being the DQL baseline).
PAPER = {
    "simulation_average": {"hddpg": 0.9614, "ddpg": 0.94, "dql": 0.9285},
    "real_robot": {"A": {"hddpg": 0.92, "ddpg": 0.85, "dql": 0.85}, "B": {"hddpg": 0.92, "ddpg": 0.86, "dql": 0.89},
                   "C": {"hddpg": 0.90, "ddpg": 0.89, "dql": 0.88}, "D": {"hddpg": 0.93, "ddpg": 0.90, "dql": 0.84},
                   "E": {"hddpg": 0.94, "ddpg": 0.90, "dql": 0.88}},
    "real_robot_average": {"hddpg": 0.922, "ddpg": 0.88, "dql": 0.868},
}


def comparison_rows(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    """A Table-4-like grid: one line per object, our success per policy and the paper's beside it
    (real robot per object; the last line the averages, against the paper's simulation averages)."""
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    objects = list(dict.fromkeys(r["keyboard"] for r in rows))
    paper_cols = [p for p in policies if p in PAPER["simulation_average"]]
    header = ["object", *[f"{p} (typist)" for p in policies], *[f"{p} (paper)" for p in paper_cols]]
    cell = {(r["keyboard"], r["policy"]): r["success_rate"] for r in rows}

    def pct(v):
        return "-" if v is None else f"{v * 100:.2f}%"
    body = []
    for obj in objects:
        real = PAPER["real_robot"].get(obj, {})
        body.append([obj, *[pct(cell.get((obj, p))) for p in policies],
                     *[(pct(real[p]) + " real") if p in real else "-" for p in paper_cols]])
    means = [np.mean([cell[(o, p)] for o in objects if cell.get((o, p)) is not None]) for p in policies]
    body.append(["average", *[pct(m) for m in means],
                 *[pct(PAPER["simulation_average"][p]) + " sim" for p in paper_cols]])
    return header, body


def rows_table(rows: list[dict], title: str):
    """The bench's rows as a rich table, one line per keyboard, policy and detector."""
    from rich.table import Table
    t = Table(title=title)
    for col in ("keyboard", "policy", "detector", "success", "mean error (mm)", "max error (mm)", "misses", "wall (s)"):
        t.add_column(col, justify="right" if col != "keyboard" else "left")
    for r in rows:
        t.add_row(r["keyboard"], r["policy"], r["detector"], f"{r['success_rate'] * 100:.2f}%", str(r["mean_error_mm"]),
                  str(r["max_error_mm"]), str(r["misses"]), f"{r['seconds']:.1f}")
    return t


def comparison_table(rows: list[dict]):
    """`comparison_rows` as a rich table."""
    from rich.table import Table
    header, body = comparison_rows(rows)
    t = Table(title="success per object, typist (simulation) beside the paper (Fig. 8: simulation averages; "
                    "Table 4: real robot)")
    for col in header:
        t.add_column(col, justify="right" if col != "object" else "left")
    for r in body:
        t.add_row(*r)
    return t


def bench_chart(rows: list[dict], path, title: str = "") -> None:
    """Grouped bars like the paper's Fig. 8: success per object, one bar per policy."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    objects = list(dict.fromkeys(r["keyboard"] for r in rows))
    cell = {(r["keyboard"], r["policy"]): r["success_rate"] or 0.0 for r in rows}
    fig, ax = plt.subplots(figsize=(9, 4.5), dpi=110)
    colours = colours_for(policies)
    width = 0.8 / len(policies)
    for i, pol in enumerate(policies):
        xs = np.arange(len(objects)) + (i - (len(policies) - 1) / 2) * width
        ax.bar(xs, [100 * cell.get((o, pol), 0.0) for o in objects], width, label=pol, color=colours[pol])
    ax.axhline(100 * PAPER["simulation_average"]["hddpg"], color="grey", linestyle="--", linewidth=1,
               label="paper: HDDPG, simulation")
    ax.set_xticks(np.arange(len(objects)), objects)
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 105)
    ax.set_title("calibration success per object" + (f" ({title})" if title else ""))
    ax.grid(axis="y", alpha=0.3)
    ax.legend(ncol=len(policies) + 1, loc="upper center", bbox_to_anchor=(0.5, -0.08), frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def run_trial(keyboard: Keyboard, policy_name: str, seed: int, yaw_range_deg: float = 5.0,
              detector: str | None = None, randomize: bool = False):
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
              yaw_range_deg: float = 5.0, on_trial=None, pool=None, detector: str | None = None,
              randomize: bool = False) -> BenchRow:
    """One row: `trials` calibrations on seeds seed..seed+trials-1, in `pool` (an executor) if given.
    Results are gathered in seed order, so a row is the same however many processes ran it."""
    start = time.perf_counter()
    detector = detector or get_policy(policy_name).detector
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
