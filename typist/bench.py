"""The calibration benchmark: trials of pressing 'A' and 'L' on seeded scenes, per keyboard and policy.

Trial i of a row uses scene seed `seed + i`, so any row can be rerun alone. Success is the paper's
(DESIGN.md); the press error is measured against the simulator's ground truth.
"""
from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .calibrate import calibrate
from .camera_calibration import CameraCalibrationError
from .colours import colours_for
from .drivers import sim
from .drivers.base import DriverError
from .drivers.robot_view import robot_view
from .keyboard import Keyboard
from .keyframe import KeyFrameError
from .kinematics import IKError
from .perception.keyboard_detector import DetectionError
from .policies import get_policy
from .scoring import camera_error, press_errors_mm


@dataclass
class BenchRow:
    keyboard: str
    policy: str
    detector: str
    trials: int
    successes: int              # the paper's: first presses alone
    errors_mm: list[float]
    misses: int                 # reference presses that registered no key
    seconds: float              # wall time of the row
    sim_seconds: float          # simulated time of all its calibrations
    seeds: tuple[int, int]      # first and last scene seed
    camera_calibration: bool = True
    closed_loop: bool = True
    successes_after_retries: int = 0
    retries: int = 0            # keystroke-feedback presses over all trials
    camera_errors: list[tuple[float, float]] = None     # per trial with a calibrated camera: (mm, deg)
    failures: dict[str, int] = None     # why trials failed before pressing, counted

    def as_dict(self) -> dict:
        errs = np.array(self.errors_mm) if self.errors_mm else np.array([np.nan])
        cams = np.array(self.camera_errors) if self.camera_errors else np.full((1, 2), np.nan)

        def stat(values, fn):
            return None if np.isnan(values).all() else round(float(fn(values)), 3)
        return {
            "keyboard": self.keyboard, "policy": self.policy, "detector": self.detector,
            "camera_calibration": self.camera_calibration, "closed_loop": self.closed_loop, "trials": self.trials,
            "success_rate": round(self.successes / self.trials, 4) if self.trials else None,
            "success_after_retries": round(self.successes_after_retries / self.trials, 4) if self.trials else None,
            "mean_error_mm": stat(errs, np.nanmean), "max_error_mm": stat(errs, np.nanmax),
            "camera_error_mm": stat(cams[:, 0], np.nanmean), "camera_error_deg": stat(cams[:, 1], np.nanmean),
            "max_camera_error_mm": stat(cams[:, 0], np.nanmax), "max_camera_error_deg": stat(cams[:, 1], np.nanmax),
            "successes": self.successes, "successes_after_retries": self.successes_after_retries,
            "retries": self.retries, "misses": self.misses, "failures": dict(self.failures or {}),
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


def variant(row: dict) -> str:
    """A row's pipeline in a word or three: its policy, and the calibration steps it went without."""
    label = row["policy"]
    if not row.get("camera_calibration", True):
        label += " -camera"
    if not row.get("closed_loop", True):
        label += " -loop"
    return label


def short_names(names) -> dict[str, str]:
    """What the tables and the chart call each keyboard: a keyboard file by its file name without
    ".json" (a path eats an 80-column table), with as many of its folders as tell it from the others
    ("x/b", "y/b"); built-ins keep their names, and the JSON keeps every name whole."""
    names = list(dict.fromkeys(names))
    parts = {n: Path(n).with_suffix("").parts if n.endswith(".json") else (n,) for n in names}
    depth = dict.fromkeys(names, 1)
    while True:
        shown = {n: "/".join(parts[n][-depth[n]:]) for n in names}
        counts = Counter(shown.values())
        clash = [n for n in names if counts[shown[n]] > 1 and depth[n] < len(parts[n])]
        if not clash:           # what still shares a name ("A" and ./A.json) is shown whole
            return {n: v if counts[v] == 1 else n for n, v in shown.items()}
        for n in clash:
            depth[n] += 1


def comparison_rows(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    """A Table-4-like grid: one line per object, our success per pipeline and the paper's beside it
    (real robot per object; the last line the averages, against the paper's simulation averages)."""
    policies = list(dict.fromkeys(variant(r) for r in rows))
    objects = list(dict.fromkeys(r["keyboard"] for r in rows))
    paper_cols = [p for p in dict.fromkeys(r["policy"] for r in rows) if p in PAPER["simulation_average"]]
    header = ["object", *[f"{p} (typist)" for p in policies], *[f"{p} (paper)" for p in paper_cols]]
    cell = {(r["keyboard"], variant(r)): r["success_rate"] for r in rows}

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
    """The bench's rows as a rich table, one line per keyboard, policy and detector. Narrow enough for an
    80-column terminal: no vertical rules, and a calibration step a row went without is marked on its
    policy (`variant`: "hddpg -loop")."""
    from rich import box
    from rich.table import Table
    policies = [variant(r) for r in rows]
    shown = short_names(r["keyboard"] for r in rows)

    def longest_word(names) -> int:           # names wrap at their spaces, never cut
        return max(len(w) for n in names for w in n.split())
    min_widths = {"keyboard": longest_word(["keyboard", *shown.values()]),
                  "policy": longest_word(["policy", *policies])}
    t = Table(title=title, box=box.SIMPLE_HEAD, padding=0, pad_edge=False)
    for col in ("keyboard", "policy", "detector", "first\npress", "after\nretries", "err\nmm", "max\nmm", "camera\nmm/deg",
                "misses", "wall\ns"):
        t.add_column(col, justify="left" if col in ("keyboard", "policy", "detector") else "right",
                     min_width=min_widths.get(col))
    for r, policy in zip(rows, policies):
        cam = "-" if r.get("camera_error_mm") is None else f"{r['camera_error_mm']:.2f}/{r['camera_error_deg']:.3f}"
        t.add_row(shown[r["keyboard"]], policy, r["detector"], f"{r['success_rate'] * 100:.1f}%",
                  "-" if r.get("success_after_retries") is None else f"{r['success_after_retries'] * 100:.1f}%",
                  _mm(r["mean_error_mm"]), _mm(r["max_error_mm"]), cam, str(r["misses"]), f"{r['seconds']:.0f}")
    return t


def _mm(v) -> str:
    return "-" if v is None else f"{v:.2f}"


def comparison_table(rows: list[dict]):
    """`comparison_rows` as a rich table (typist's policies, then the paper's figures; the title says
    which of the paper's are the real robot's and which simulation's)."""
    from rich import box
    from rich.table import Table
    header, body = comparison_rows(rows)
    shown = short_names(r["keyboard"] for r in rows)
    t = Table(title="success per object: typist in simulation; the paper's real robot per object (Table 4), "
                    "its simulation average (Fig. 8)", box=box.SIMPLE_HEAD, padding=0, pad_edge=False)
    for col in header:
        t.add_column(col.replace(" (", "\n("), justify="right" if col != "object" else "left")
    for obj, *cells in body:
        t.add_row(shown.get(obj, obj), *(v.removesuffix(" real").removesuffix(" sim") for v in cells))
    return t


def bench_chart(rows: list[dict], path, title: str = "") -> None:
    """Grouped bars like the paper's Fig. 8: success per object, one bar per policy."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    policies = list(dict.fromkeys(variant(r) for r in rows))
    objects = list(dict.fromkeys(r["keyboard"] for r in rows))
    cell = {(r["keyboard"], variant(r)): r["success_rate"] or 0.0 for r in rows}
    fig, ax = plt.subplots(figsize=(9, 4.5), dpi=110)
    colours = colours_for(policies)
    width = 0.8 / len(policies)
    for i, pol in enumerate(policies):
        xs = np.arange(len(objects)) + (i - (len(policies) - 1) / 2) * width
        ax.bar(xs, [100 * cell.get((o, pol), 0.0) for o in objects], width, label=pol, color=colours[pol])
    ax.axhline(100 * PAPER["simulation_average"]["hddpg"], color="grey", linestyle="--", linewidth=1,
               label="paper: HDDPG, simulation")
    shown = short_names(objects)
    ax.set_xticks(np.arange(len(objects)), [shown[o] for o in objects])
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 105)
    ax.set_title("calibration success per object" + (f" ({title})" if title else ""))
    ax.grid(axis="y", alpha=0.3)
    ax.legend(ncol=len(policies) + 1, loc="upper center", bbox_to_anchor=(0.5, -0.08), frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def run_trial(keyboard: Keyboard, policy_name: str, seed: int, yaw_range_deg: float = 5.0,
              detector: str | None = None, randomize: bool = False, camera: bool = True,
              closed_loop: bool = True, faults: tuple[str, ...] = ()) -> dict:
    """One calibration on a fresh scene (its camera self-calibrated anew, never saved). A keyboard the
    camera could not find, a camera that could not be calibrated, keys the arms could not reach, or a
    fault the robot stopped on is a failed trial (no presses; `failure` says why). `faults`: --fault
    specs, counted in the calibration's keystrokes."""
    from .drivers.sim_faults import parse_fault
    injected = [parse_fault(spec, keyboard) for spec in faults]
    driver, truth = sim.open_sim(keyboard, seed, yaw_range_deg, randomize=randomize, faults=injected,
                                 count="keystrokes")
    if truth.faults is not None:
        truth.faults.reached(0)
    out = {"success": False, "after": False, "errors": {"left": None, "right": None}, "retries": 0,
           "camera": None, "failure": None}
    try:
        cal = calibrate(robot_view(driver), keyboard, get_policy(policy_name), detector, camera=camera,
                        closed_loop=closed_loop, save_camera=False)
        out.update(success=cal.success, after=cal.success_after_retries, retries=len(cal.retries),
                   errors=press_errors_mm(cal, truth, keyboard))
        if camera:
            err = camera_error(driver, truth)
            out["camera"] = (err["mm"], err["deg"])
    except (DetectionError, IKError, CameraCalibrationError, KeyFrameError, DriverError) as e:
        out["failure"] = type(e).__name__       # a failed trial, counted; the row goes on
    finally:
        out["sim_seconds"] = driver.time()
        driver.close()
    return out


def bench_row(keyboard: Keyboard, label: str, policy_name: str, trials: int, seed: int,
              yaw_range_deg: float = 5.0, on_trial=None, pool=None, detector: str | None = None,
              randomize: bool = False, camera: bool = True, closed_loop: bool = True,
              faults: tuple[str, ...] = ()) -> BenchRow:
    """One row: `trials` calibrations on seeds seed..seed+trials-1, in `pool` (an executor) if given.
    Results are gathered in seed order, so a row is the same however many processes ran it."""
    start = time.perf_counter()
    detector = detector or get_policy(policy_name).detector
    row = BenchRow(label, policy_name, detector, trials, 0, [], 0, 0.0, 0.0, (seed, seed + trials - 1), camera,
                   closed_loop, 0, 0, [], {})
    args = [(keyboard, policy_name, seed + i, yaw_range_deg, detector, randomize, camera, closed_loop, faults)
            for i in range(trials)]
    results = (pool.map(run_trial, *zip(*args)) if pool is not None else (run_trial(*a) for a in args))
    for r in results:
        row.successes += r["success"]
        row.successes_after_retries += r["after"]
        row.retries += r["retries"]
        row.sim_seconds += r["sim_seconds"]
        if r["camera"] is not None:
            row.camera_errors.append(r["camera"])
        if r["failure"]:
            row.failures[r["failure"]] = row.failures.get(r["failure"], 0) + 1
        for e in r["errors"].values():
            if e is None:
                row.misses += 1
            else:
                row.errors_mm.append(e)
        if on_trial:
            on_trial()
    row.seconds = time.perf_counter() - start
    return row
