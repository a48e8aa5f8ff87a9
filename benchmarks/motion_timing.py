"""How near to time-optimal are typing's arm motions? Every joint path `typist type` sends on a scene,
timed four ways under the same joint speed and acceleration limits:

- typist's `JointPath` (drivers/base.py: a C1 cubic through the IK waypoints, timed along it by
  toppra, the time-optimal path parametrisation of Pham & Pham 2018, then checked at every control
  tick), as the driver streams it;
- the trapezoid along the same cubic's path parameter that timed it before (JointPath's fallback);
- toppra on its own cubic spline through the same waypoints (the library's usual use);
- a bound no timing of any path between the same two poses can beat: bang-bang on the joint with the
  largest change (the one `benchmarks/typing_bound.py` uses per move).

    python benchmarks/motion_timing.py --keyboard A --seed 0 --randomize

Prints the sums over the scene's paths, each against the bound, and the peak joint speed and
acceleration of each timing sampled at the control period, as fractions of the limits (toppra keeps
its constraints at its grid points; between them it may pass them).
"""
from __future__ import annotations

import argparse
import contextlib
import time

import numpy as np

PANGRAM = "The quick brown fox jumps over the lazy dog."


def record_paths(keyboard: str, seed: int, randomize: bool, text: str):
    """The joint paths (start pose, waypoints) typing sends on this scene, calibration's excluded."""
    from typing_bound import ready_to_type
    driver, _, writer = ready_to_type(keyboard, seed, randomize)
    try:
        paths, send = [], driver.move_path

        def recorded(path, *args, **kwargs):
            q = driver.joint_positions()
            paths.append(({n: q[n] for n in path[-1]}, path))
            return send(path, *args, **kwargs)

        driver.move_path = recorded
        report = writer.type_text(text)
        model = driver.model
        return paths, model.velocity_limit, model.acceleration_limit, driver.control_dt, report.exact
    finally:
        driver.close()


@contextlib.contextmanager
def trapezoid_timing():
    """JointPath as it timed paths before toppra (b0e5183): its fallback, the trapezoid along s, slowed
    with the margin it had then."""
    import typist.drivers.base as base
    solver, margin = base._toppra_speeds, base.RATE_MARGIN
    base._toppra_speeds, base.RATE_MARGIN = (lambda *args: None), 1.01
    try:
        yield
    finally:
        base._toppra_speeds, base.RATE_MARGIN = solver, margin


def peaks(q: np.ndarray, dt: float, vmax: float, amax: float) -> tuple[float, float]:
    """Peak joint speed and acceleration of positions sampled every dt, from rest, as fractions (as
    JointPath.peak_rates, for toppra's own trajectory)."""
    v = np.vstack([np.zeros((1, q.shape[1])), np.diff(q, axis=0) / dt])
    a = np.diff(v, axis=0) / dt
    return float(np.abs(v).max() / vmax), float(np.abs(a).max() / amax)


def toppra_timing(path, knots: np.ndarray, vmax: float, amax: float, dt: float):
    """toppra's time-optimal timing of `path` (at rest at both ends), sampled every dt."""
    import toppra
    import toppra.algorithm
    import toppra.constraint
    toppra.setup_logging("WARNING")
    n = path.dof
    limits = [toppra.constraint.JointVelocityConstraint(np.array([[-vmax, vmax]] * n)),
              toppra.constraint.JointAccelerationConstraint(np.array([[-amax, amax]] * n))]
    grid = np.unique(np.concatenate([knots, np.linspace(knots[0], knots[-1], max(50, 10 * len(knots)))]))
    traj = toppra.algorithm.TOPPRA(limits, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")\
        .compute_trajectory(0.0, 0.0)
    t = np.arange(0.0, traj.duration + dt, dt)
    return float(traj.duration), traj(t)


def main() -> None:
    from typist.drivers.base import JointPath, rest_to_rest
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keyboard", default="A")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--randomize", action="store_true")
    ap.add_argument("--text", default=PANGRAM)
    args = ap.parse_args()
    paths, vmax, amax, dt, exact = record_paths(args.keyboard, args.seed, args.randomize, args.text)
    rows = []
    solve = 0.0
    for start, path in paths:
        names = list(path[-1])
        q = np.array([[start[n] for n in names]] + [[w[n] for n in names] for w in path], float)
        seg = np.max(np.abs(np.diff(q, axis=0)), axis=1)
        q = q[np.concatenate([[True], seg > 1e-12])]
        if len(q) < 2:
            continue
        s = np.concatenate([[0.0], np.cumsum(seg[seg > 1e-12])])
        import toppra
        t_spline, q_spline = toppra_timing(toppra.SplineInterpolator(s, q, bc_type="clamped"), s, vmax, amax, dt)
        t0 = time.perf_counter()
        ours = JointPath([start] + path, vmax, amax, 0.0, dt)
        solve += time.perf_counter() - t0
        with trapezoid_timing():
            before = JointPath([start] + path, vmax, amax, 0.0, dt)
        bound = max(rest_to_rest(d, vmax, amax) for d in q[-1] - q[0])
        fractions = lambda rates: (rates[0] / vmax, rates[1] / amax)
        rows.append((ours.duration, t_spline, bound, *fractions(ours.peak_rates(dt)),
                     *peaks(q_spline, dt, vmax, amax), before.duration, *fractions(before.peak_rates(dt))))
    r = np.array(rows)
    print(f"{args.keyboard} seed {args.seed}{' randomised' if args.randomize else ''}: {len(r)} paths typing sent "
          f"({'exact' if exact else 'NOT exact'}); sums of their durations:")
    print(f"  typist JointPath     {r[:, 0].sum():6.3f} s  ({r[:, 0].sum() / r[:, 2].sum():.3f}x the bound; peaks "
          f"{r[:, 3].max():.3f} / {r[:, 4].max():.3f} of the speed / acceleration limits; "
          f"{1000 * solve / len(r):.1f} ms a path to time)")
    print(f"  trapezoid (before)   {r[:, 7].sum():6.3f} s  ({r[:, 7].sum() / r[:, 2].sum():.3f}x; peaks "
          f"{r[:, 8].max():.3f} / {r[:, 9].max():.3f})")
    print(f"  toppra on a spline   {r[:, 1].sum():6.3f} s  ({r[:, 1].sum() / r[:, 2].sum():.3f}x; peaks "
          f"{r[:, 5].max():.3f} / {r[:, 6].max():.3f})")
    print(f"  bound                {r[:, 2].sum():6.3f} s  (bang-bang on each path's largest joint change)")
    print(f"  JointPath shorter than the trapezoid by more than 1 ms on {int((r[:, 0] < r[:, 7] - 1e-3).sum())} "
          f"of {len(r)} paths, longer on {int((r[:, 0] > r[:, 7] + 1e-3).sum())}")


if __name__ == "__main__":
    main()
