"""The region-of-interest filter (paper Section 3.1, steps 2 and 4).

A binary matrix the size of the frame, one inside the detected boxes (keyboard and arms) and zero
elsewhere, brought to the CAE code's size with nearest-neighbour sampling (so it stays binary) and
multiplied element-wise with the code.
"""
from __future__ import annotations

import cv2
import numpy as np

from .frames import CODE_SHAPE


def roi_mask(boxes_px: list[np.ndarray], frame_shape: tuple[int, int]) -> np.ndarray:
    """H x W uint8 {0, 1}: ones inside any box (x1, y1, x2, y2 in px, clipped to the frame)."""
    h, w = frame_shape
    mask = np.zeros((h, w), np.uint8)
    for box in boxes_px:
        x1, y1 = int(np.floor(max(box[0], 0))), int(np.floor(max(box[1], 0)))
        x2, y2 = int(np.ceil(min(box[2], w))), int(np.ceil(min(box[3], h)))
        if x2 > x1 and y2 > y1:
            mask[y1:y2, x1:x2] = 1
    return mask


def resize_mask(mask: np.ndarray, shape: tuple[int, int] = CODE_SHAPE) -> np.ndarray:
    """A binary mask brought to `shape` (H, W), still binary."""
    return cv2.resize(mask, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)


def apply_roi(code: np.ndarray, boxes_px: list[np.ndarray], frame_shape: tuple[int, int]) -> np.ndarray:
    """The HDDPG state: the code with everything outside the boxes set to zero."""
    return code * resize_mask(roi_mask(boxes_px, frame_shape), code.shape).astype(code.dtype)
