"""Measuring the detector on held-out frames: box IoU and the start points it yields, per keyboard."""
from __future__ import annotations

import numpy as np

from ..keyboard import builtin_keyboard
from ..robot_model import load_robot
from .dataset import FrameSet
from .detector import Detector, box_iou
from .frames import BOX_SCALE, intrinsics
from .start_points import RULES, start_points

IOU_GOAL = 0.9


def evaluate_detector(det: Detector, frames: FrameSet, table_z: float, batch: int = 256) -> list[dict]:
    """One row per keyboard and one for all: keyboard IoU (mean, 5th percentile, share >= 0.9) over all
    frames and over those with both arms at home (the view Eq. 7 is computed from; elsewhere an arm may
    hide part of the keyboard, whose labelled box is its whole extent), hand detection, and the error
    (mm, keyboard plane) of the start points over 'A' and 'L' that each rule gives from the detected
    box, beside the same from the true box. Start points are measured on the home frames only."""
    k = intrinsics(load_robot().camera)
    outputs = [det.predict_batch(frames.frames[i:i + batch]) for i in range(0, len(frames), batch)]
    pred, prob = (np.concatenate(parts) for parts in zip(*outputs))
    iou = box_iou(pred, frames.boxes)
    errors = {(src, rule): np.zeros((len(frames), 2)) for src in ("detected", "true") for rule in RULES}
    keyboards = {}
    for i in np.flatnonzero(frames.arms_home):
        name = str(frames.keyboard[i])
        kb = keyboards.setdefault(name, builtin_keyboard(name))
        for src, box in (("detected", pred[i, 0]), ("true", frames.boxes[i, 0])):
            for rule in RULES:
                pts = start_points(box * BOX_SCALE, kb, frames.camera_pose[i], k, table_z, rule)
                errors[src, rule][i] = [np.linalg.norm(pts[arm][:2] - frames.ref_base[i, j, :2]) * 1000
                                        for j, arm in enumerate(("left", "right"))]
    rows = []
    names = sorted(set(map(str, frames.keyboard)))
    for name in names + ["all"]:
        sel = np.ones(len(frames), bool) if name == "all" else frames.keyboard == name
        kb_iou = iou[sel, 0]
        hands = frames.present[sel, 1:]
        found = prob[sel, 1:] > 0.5
        home = iou[sel & frames.arms_home, 0]
        row = {"keyboard": name, "frames": int(sel.sum()), "iou_mean": round(float(kb_iou.mean()), 4),
               "iou_p05": round(float(np.quantile(kb_iou, 0.05)), 4),
               "iou_at_least_0.9": round(float((kb_iou >= IOU_GOAL).mean()), 4),
               "home_frames": int(len(home)), "home_iou_mean": round(float(home.mean()), 4) if len(home) else None,
               "home_iou_at_least_0.9": round(float((home >= IOU_GOAL).mean()), 4) if len(home) else None,
               "hand_recall": round(float((found & hands).sum() / max(hands.sum(), 1)), 4),
               "hand_false_alarms": int((found & ~hands).sum()),
               "hand_iou_mean": round(float(iou[sel, 1:][hands & found].mean()), 4) if (hands & found).any() else None}
        at_home = sel & frames.arms_home
        for (src, rule), err in errors.items():
            row[f"{rule}_{src}_mm"] = {"A": round(float(err[at_home, 0].mean()), 2),
                                       "L": round(float(err[at_home, 1].mean()), 2)}
        rows.append(row)
    return rows
