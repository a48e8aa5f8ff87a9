"""The convolutional auto-encoder (paper Section 3.3, Fig. 4): a learning frame <-> a 40x68 code.

The encoder halves the 136x80 frame in each direction and squeezes its colour into one channel, the
40x68 map that Table 2's actor takes as input (a twelfth of the frame's values). The decoder brings the
code back to the frame; it exists only to train the encoder without labels (mean squared error).
"""
from __future__ import annotations

import math

import cv2
import numpy as np
import torch
from torch import nn

from ..model_files import SavedNet
from .dataset import FrameSet
from .detector import to_tensor
from .frames import CODE_SHAPE, FRAME_SIZE
from .training import run_epochs

KIND = "typist-cae"
HOW_TO_GET = "train one with `typist train --algo cae` (see models/cae.md)"


class ConvAutoEncoder(nn.Module):
    def __init__(self, width: int = 32):
        super().__init__()
        self.config = {"width": width}
        w = width
        # The encoder runs at every environment step, so it is kept small (about 8 M multiply-adds);
        # the decoder only ever runs in training.
        self.encoder = nn.Sequential(
            nn.Conv2d(3, w // 2, 4, stride=2, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(w // 2, w // 2, 3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(w // 2, 1, 3, padding=1), nn.Sigmoid())
        self.decoder = nn.Sequential(
            nn.Conv2d(1, w, 3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(w, w, 3, padding=1), nn.ReLU(inplace=True),
            nn.ConvTranspose2d(w, w // 2, 4, stride=2, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(w // 2, 3, 3, padding=1), nn.Sigmoid())

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        code = self.encoder(x)
        return code, self.decoder(code)


class Encoder(SavedNet):
    """A trained CAE, used for its encoder: frames -> 40x68 codes in [0, 1]."""
    kind, net_class, default_file, how_to_get = KIND, ConvAutoEncoder, "cae.pt", HOW_TO_GET

    @torch.no_grad()
    def encode_batch(self, frames: np.ndarray) -> np.ndarray:
        """N x H x W x 3 uint8 frames -> N x 40 x 68 float32 codes."""
        if frames.shape[1:3] != (FRAME_SIZE[1], FRAME_SIZE[0]):
            raise ValueError(f"the CAE takes {FRAME_SIZE[0]}x{FRAME_SIZE[1]} frames, got "
                             f"{frames.shape[2]}x{frames.shape[1]}")
        return self.net.encoder(to_tensor(frames))[:, 0].numpy()

    def __call__(self, frame: np.ndarray) -> np.ndarray:
        return self.encode_batch(frame[None])[0]

    @torch.no_grad()
    def reconstruct(self, frames: np.ndarray) -> np.ndarray:
        _, rec = self.net(to_tensor(frames))
        return (rec.permute(0, 2, 3, 1).numpy() * 255).round().astype(np.uint8)


def reconstruction_error(enc: Encoder, frames: FrameSet, batch: int = 256) -> dict:
    """Mean squared error per pixel and channel (frames scaled to [0, 1]) and the PSNR it means."""
    total, count = 0.0, 0
    with torch.no_grad():
        for i in range(0, len(frames), batch):
            x = to_tensor(frames.frames[i:i + batch])
            _, rec = enc.net(x)
            total += float(((rec - x) ** 2).sum())
            count += x.numel()
    mse = total / count
    return {"mse": mse, "psnr_db": 10 * math.log10(1 / mse)}


def train_cae(train: FrameSet, val: FrameSet, epochs: int, seed: int, width: int = 32, batch: int = 32,
              lr: float = 2e-3, log=print) -> tuple[Encoder, list[dict]]:
    """Adam with a one-cycle schedule on the mean squared reconstruction error."""
    torch.manual_seed(seed)
    net = ConvAutoEncoder(width)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    x_all = to_tensor(train.frames)

    def batch_loss(idx: torch.Tensor) -> torch.Tensor:
        x = x_all[idx]
        return nn.functional.mse_loss(net(x)[1], x)

    def measure() -> dict:
        return {f"val_{k}": v for k, v in reconstruction_error(Encoder(net), val).items()}

    history = run_epochs(net, opt, lr, len(train), epochs, batch, np.random.default_rng(seed), batch_loss, measure,
                         "train_mse", log)
    return Encoder(net), history


def comparison_image(enc: Encoder, frames: np.ndarray, scale: int = 3) -> np.ndarray:
    """Rows of (input | code | reconstruction), enlarged, as an RGB image."""
    codes = enc.encode_batch(frames)
    recs = enc.reconstruct(frames)
    rows = []
    for frame, code, rec in zip(frames, codes, recs):
        big = lambda im: cv2.resize(im, (im.shape[1] * scale, im.shape[0] * scale),  # noqa: E731
                                    interpolation=cv2.INTER_NEAREST)
        code_rgb = np.repeat((code * 255).astype(np.uint8)[:, :, None], 3, 2)
        code_big = cv2.resize(code_rgb, (FRAME_SIZE[0] * scale, FRAME_SIZE[1] * scale), interpolation=cv2.INTER_NEAREST)
        rows.append(np.hstack([big(frame), np.full((FRAME_SIZE[1] * scale, 4, 3), 255, np.uint8), code_big,
                               np.full((FRAME_SIZE[1] * scale, 4, 3), 255, np.uint8), big(rec)]))
    gap = np.full((4, rows[0].shape[1], 3), 255, np.uint8)
    return np.vstack([r for row in rows for r in (row, gap)][:-1])


assert CODE_SHAPE == (FRAME_SIZE[1] // 2, FRAME_SIZE[0] // 2)
