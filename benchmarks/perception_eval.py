"""Measure a detector on held-out frames: keyboard-box IoU and the Eq. 7 / fit start-point errors per keyboard.

    python benchmarks/perception_eval.py --model models/detector.pt --frames data/val.npz --out detector_eval.json
    python benchmarks/perception_eval.py --frames data/val.npz --cae-image models/cae_reconstructions.png

The frames come from `typist dataset` (their seed is in the command that wrote them); the figures are
what `typist train --algo detector` reports at the end of training, for a model that already exists.
"""
from __future__ import annotations

import argparse
import json

import cv2

from typist.perception.cae import Encoder, comparison_image, reconstruction_error
from typist.perception.dataset import FrameSet
from typist.perception.detector import Detector
from typist.perception.evaluate import evaluate_detector
from typist.robot_model import load_robot

CAE_FRAMES = (0, 160, 310, 470, 620, 790)     # the held-out frames drawn on models/cae.md


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", default=None, help="detector file (default models/detector.pt)")
    ap.add_argument("--frames", required=True)
    ap.add_argument("--out", default=None)
    ap.add_argument("--cae", default=None, help="CAE file (default models/cae.pt), with --cae-image")
    ap.add_argument("--cae-image", default=None, help="also write the CAE's inputs | codes | reconstructions here")
    args = ap.parse_args()
    frames = FrameSet.load(args.frames)
    if args.cae_image:
        enc = Encoder.load(args.cae)
        picks = [i for i in CAE_FRAMES if i < len(frames)]
        cv2.imwrite(args.cae_image, comparison_image(enc, frames.frames[picks])[:, :, ::-1])
        print(f"CAE on these frames: {reconstruction_error(enc, frames)}; frames {picks} drawn in {args.cae_image}")
    rows = evaluate_detector(Detector.load(args.model), frames, load_robot().table_z)
    print(f"{'':<10}{'':>7}{'all frames':^24}{'arms at home':^22}{'':>7}{'start error, arms at home (mm, A / L)':^44}")
    print(f"{'keyboard':<10}{'frames':>7}{'IoU mean':>9}{'p05':>7}{'>=0.9':>8}{'IoU mean':>11}{'>=0.9':>8}{'':>3}"
          f"{'hands':>7}{'Eq.7 true box':>16}{'Eq.7':>14}{'fit':>13}")
    for r in rows:
        e7t, e7, fit = r["eq7_true_mm"], r["eq7_detected_mm"], r["fit_detected_mm"]
        print(f"{r['keyboard']:<10}{r['frames']:>7}{r['iou_mean']:>9.3f}{r['iou_p05']:>7.3f}{r['iou_at_least_0.9']:>8.1%}"
              f"{r['home_iou_mean']:>11.3f}{r['home_iou_at_least_0.9']:>8.1%}{'':>3}{r['hand_recall']:>7.1%}"
              f"{e7t['A']:>9.1f} / {e7t['L']:<5.1f}{e7['A']:>6.1f} / {e7['L']:<5.1f}{fit['A']:>6.1f} / {fit['L']:<5.1f}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"model": args.model or "models/detector.pt", "frames": args.frames, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
