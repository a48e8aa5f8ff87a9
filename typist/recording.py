"""Videos of a run: frames from the head camera or a third-person view, at a fixed rate of the
driver's clock, written as MP4 with OpenCV."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from .errors import check_output_file

VIEWS = ("overview", "head")


class VideoRecorder:
    def __init__(self, path: str | Path, render, fps: float = 30.0, caption=None):
        """`render()` returns an RGB frame; it is called every 1/fps seconds of driver time.
        `caption()`, if given, returns a line drawn under the picture (what has been typed)."""
        self.path = Path(path)
        check_output_file(self.path, "--record", ".mp4")
        self.render, self.period, self.caption = render, 1.0 / fps, caption
        self.fps = fps
        self.writer = None
        self.next_t = 0.0
        self.frames = 0

    def tick(self, driver) -> None:
        if driver.time() + 1e-9 < self.next_t:
            return
        self.next_t = driver.time() + self.period
        self.add(self.render())

    def add(self, frame: np.ndarray) -> None:
        if self.caption is not None:
            frame = self._captioned(frame, self.caption())
        if self.writer is None:
            h, w = frame.shape[:2]
            self.writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
        self.writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        self.frames += 1

    @staticmethod
    def _captioned(frame: np.ndarray, text: str) -> np.ndarray:
        """The frame with a dark band below it showing the end of `text` (newline and tab as \\n, \\t)."""
        h, w = frame.shape[:2]
        band = np.full((28, w, 3), 20, np.uint8)
        shown = text.replace("\n", "\\n").replace("\t", "\\t")   # the font has only printable ASCII
        max_chars = max(10, w // 9)
        if len(shown) > max_chars:
            shown = "..." + shown[-(max_chars - 3):]
        cv2.putText(band, shown + "_", (6, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (235, 235, 235), 1, cv2.LINE_AA)
        return np.vstack([frame, band])

    def hold_end(self, seconds: float = 1.0) -> None:
        """The scene as the run left it, held for `seconds`: the video's last frames show everything
        typed (the keystroke of the last press arrives after the last frame the ticks drew)."""
        if self.render is not None:
            frame = self.render()
            for _ in range(max(1, round(seconds * self.fps))):
                self.add(frame)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()
            self.writer = None
