"""Camera self-calibration against the simulator's truth, on randomised scenes.

For each seed: a fresh randomised scene (the camera mounted up to +-1 cm / +-1 deg off, joint zero
offsets, light, noise, blur), `self_calibrate` exactly as `typist camera` runs it, then the camera the
robot now uses against the true one: the optical centre's distance (mm), the rotation between them
(deg), and what matters for pressing, how far apart the two cameras put points on the key-top plane
over the keyboard area (mm), before and after. Prints one row per seed and a summary; --out writes JSON.
--no-joint-offsets keeps everything else random but the joints exact: what is left then is the fit's
own error, and the difference is the arms' forward-kinematics error the fit takes into the camera.
The fit also estimates the arm joints' zero offsets: each row has their RMS before (the true offsets)
and after (true less estimated), and the torso's true offset, which turns the camera and both arms
alike, so that no fit to the arms can see it: it stays in the camera's rotation against the truth.

    python benchmarks/camera_calibration.py --seeds 60 --jobs 2 --out camera.json
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def plane_error_mm(driver, truth) -> float:
    from typist.perception.frames import pixel_to_plane, project
    k = driver.model.camera.intrinsics()
    xs, ys = np.meshgrid(np.linspace(0.22, 0.40, 5), np.linspace(-0.22, 0.22, 7))
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, truth.table_z + 0.025)])
    back = pixel_to_plane(project(pts, truth.camera_pose(), k), driver.camera_pose(), k, pts[0, 2])
    return float(np.mean(np.linalg.norm(back - pts, axis=1)) * 1000)


def rms_deg(values: np.ndarray) -> float:
    return round(float(np.degrees(np.sqrt(np.mean(values ** 2)))), 4) if len(values) else 0.0


def one(seed: int, keyboard: str, joint_offsets: bool = True) -> dict:
    import dataclasses

    import typist.drivers.sim as sim
    from typist.camera_calibration import CameraCalibrationError, apply, self_calibrate
    from typist.drivers.sim import open_sim
    if not joint_offsets:       # the scene's other unknowns as drawn, the joints' zeros exact
        drawn = sim.scene_unknowns
        sim.scene_unknowns = lambda s, model: dataclasses.replace(drawn(s, model), joint_offsets=())
    from typist.keyboard import builtin_keyboard
    from typist.scoring import camera_error
    driver, truth = open_sim(builtin_keyboard(keyboard), seed, randomize=True)
    try:
        before = {**camera_error(driver, truth), "plane_mm": round(plane_error_mm(driver, truth), 3)}
        start = time.perf_counter()
        try:
            cal = self_calibrate(driver)
        except CameraCalibrationError as e:
            return {"seed": seed, "failed": str(e), "before": before}
        wall = time.perf_counter() - start
        apply(driver, cal)
        after = {**camera_error(driver, truth), "plane_mm": round(plane_error_mm(driver, truth), 3)}
        true_zeros = truth.unknowns.offsets
        zeros = np.array([true_zeros.get(name, 0.0) for name in cal.zero_offsets])
        left = zeros - np.array(list(cal.zero_offsets.values()))
        zero_offsets = {"before_deg": rms_deg(zeros), "after_deg": rms_deg(left),
                        "torso_deg": round(float(np.degrees(true_zeros.get(driver.model.torso_joint, 0.0))), 4)}
        return {"seed": seed, "before": before, "after": after, **cal.quality(), "wall_seconds": round(wall, 2),
                "zero_offsets": zero_offsets}
    finally:
        driver.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=60, help="seeds 0..N-1")
    ap.add_argument("--keyboard", default="A", help="the keyboard in the scene (it does not enter the fit)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--no-joint-offsets", action="store_true", help="joints' zero offsets exact (the rest random)")
    args = ap.parse_args()
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        rows = list(pool.map(one, range(args.seeds), [args.keyboard] * args.seeds,
                             [not args.no_joint_offsets] * args.seeds))
    for r in rows:
        if "failed" in r:
            print(f"seed {r['seed']:3d}: FAILED {r['failed']}")
            continue
        b, a = r["before"], r["after"]
        print(f"seed {r['seed']:3d}: before {b['mm']:6.2f} mm {b['deg']:5.2f} deg, plane {b['plane_mm']:5.1f} mm | "
              f"after {a['mm']:5.2f} mm {a['deg']:5.3f} deg, plane {a['plane_mm']:4.2f} mm | "
              f"{r['points']}/{r['sightings']} sightings, {r['rms_px']:.2f} px RMS, {r['sim_seconds']:.1f} s sim | "
              f"zeros {r['zero_offsets']['before_deg']:.3f} -> {r['zero_offsets']['after_deg']:.3f} deg RMS, "
              f"torso {r['zero_offsets']['torso_deg']:+.3f} deg")
    ok = [r for r in rows if "failed" not in r]

    def stat(key, part):
        values = np.array([r[part][key] for r in ok])
        return f"mean {values.mean():.3f}, worst {values.max():.3f}"
    print(f"{len(ok)}/{len(rows)} calibrated. Camera after: {stat('mm', 'after')} mm; {stat('deg', 'after')} deg; "
          f"key-plane {stat('plane_mm', 'after')} mm (before: {stat('mm', 'before')} mm; {stat('deg', 'before')} deg; "
          f"key-plane {stat('plane_mm', 'before')} mm). Simulated time {ok[0]['sim_seconds'] if ok else 0:.2f} s each, "
          f"wall {np.mean([r['wall_seconds'] for r in ok]):.2f} s each.")
    if ok:
        zeros = {key: np.array([r["zero_offsets"][key] for r in ok]) for key in ok[0]["zero_offsets"]}
        print(f"Arm joints' zero offsets: {zeros['after_deg'].mean():.3f} deg RMS left of "
              f"{zeros['before_deg'].mean():.3f} (mean over seeds); the torso's, which no fit to the arms sees: "
              f"{np.abs(zeros['torso_deg']).mean():.3f} deg mean.")
    if args.out:
        args.out.write_text(json.dumps({"keyboard": args.keyboard, "joint_offsets": not args.no_joint_offsets,
                                        "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
