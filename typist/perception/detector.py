"""The learned detector: the paper's YOLOv4-tiny step, as a small one-stage CNN of typist's own.

One learning frame in, at most one box per class out (the keyboard, the left hand, the right hand):
a strided convolutional backbone (dilated at the end, so each cell sees a whole keyboard) makes a
10x17 grid; every cell predicts, per class, an objectness logit and a box (centre offset inside the
cell, width and height as log-fractions of the frame), as YOLO does. The most confident cell of each
class is its detection.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ..model_files import SavedNet
from .dataset import CLASSES, FrameSet
from .frames import BOX_SCALE, FRAME_SIZE
from .training import run_epochs

KIND = "typist-detector"
STRIDE = 8
PRESENT_THRESHOLD = 0.5
HOW_TO_GET = "train one with `typist train --algo detector` (see models/detector.md)"


def _block(cin: int, cout: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, padding=dilation, dilation=dilation, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class GridDetector(nn.Module):
    def __init__(self, width: int = 32):
        super().__init__()
        self.config = {"width": width}
        w = width
        self.backbone = nn.Sequential(
            _block(3, w // 2, 2), _block(w // 2, w), _block(w, w, 2), _block(w, w),
            _block(w, 2 * w, 2), _block(2 * w, 2 * w, dilation=2), _block(2 * w, 2 * w, dilation=4),
            _block(2 * w, 2 * w, dilation=8))
        self.head = nn.Conv2d(2 * w, len(CLASSES) * 5, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Bx3xHxW in [0, 1] -> B x classes x 5 x gh x gw (objectness logit, dx, dy, log w, log h)."""
        return as_grid(self.features(x))

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """`forward` before `as_grid`: the convolutions alone (what `compiled_for_cpu` compiles)."""
        return self.head(self.backbone(x - 0.5))


def as_grid(out: torch.Tensor) -> torch.Tensor:
    """The head's B x (classes * 5) x gh x gw output as B x classes x 5 x gh x gw."""
    b, _, gh, gw = out.shape
    return out.view(b, len(CLASSES), 5, gh, gw)


class _Ungridded(nn.Module):
    """A GridDetector's `features` as a module's forward (what TorchScript traces)."""
    def __init__(self, net: GridDetector):
        super().__init__()
        self.net = net

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net.features(x)


def to_tensor(frames: np.ndarray) -> torch.Tensor:
    """N x H x W x 3 uint8 -> N x 3 x H x W float in [0, 1]."""
    return torch.from_numpy(np.ascontiguousarray(frames)).permute(0, 3, 1, 2).float().div_(255.0)


def _cell_boxes(gx: torch.Tensor, gy: torch.Tensor, cell: torch.Tensor, gw: int, gh: int) -> torch.Tensor:
    """Boxes (..., 4: x1, y1, x2, y2 as fractions) that cells at grid columns `gx` and rows `gy`
    predict from their outputs `cell` (..., 5: objectness, dx, dy, log w, log h)."""
    cx = (gx + torch.sigmoid(cell[..., 1])) / gw
    cy = (gy + torch.sigmoid(cell[..., 2])) / gh
    w, h = torch.exp(cell[..., 3].clamp(max=1.0)), torch.exp(cell[..., 4].clamp(max=1.0))
    return torch.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], -1)


def decode(raw: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Per class: the best cell's box (x1, y1, x2, y2 as fractions) and its probability. B x C x 4, B x C."""
    b, c, _, gh, gw = raw.shape
    obj = raw[:, :, 0].reshape(b, c, -1)
    best = obj.argmax(-1)
    prob = torch.sigmoid(obj.gather(-1, best[..., None])[..., 0])
    cell = raw.reshape(b, c, 5, -1).gather(-1, best[:, :, None, None].expand(b, c, 5, 1))[..., 0]
    return _cell_boxes((best % gw).float(), (best // gw).float(), cell, gw, gh), prob


def detection_loss(raw: torch.Tensor, boxes: torch.Tensor, present: torch.Tensor) -> torch.Tensor:
    """YOLO-style: objectness on every cell (1 at the cell holding a box's centre), and for those cells
    an L1 loss on the box's edges plus one on its log size."""
    b, c, _, gh, gw = raw.shape
    cx = (boxes[..., 0] + boxes[..., 2]) / 2
    cy = (boxes[..., 1] + boxes[..., 3]) / 2
    gx = (cx * gw).clamp(0, gw - 1e-4).floor().long()
    gy = (cy * gh).clamp(0, gh - 1e-4).floor().long()
    target = torch.zeros(b, c, gh, gw)
    bi, ci = torch.nonzero(present, as_tuple=True)
    target[bi, ci, gy[bi, ci], gx[bi, ci]] = 1.0
    obj_loss = nn.functional.binary_cross_entropy_with_logits(raw[:, :, 0], target, pos_weight=torch.tensor(20.0))
    if len(bi) == 0:
        return obj_loss
    cell = raw[bi, ci, :, gy[bi, ci], gx[bi, ci]]            # K x 5
    pred = _cell_boxes(gx[bi, ci], gy[bi, ci], cell, gw, gh)
    true = boxes[bi, ci]
    edge_loss = (torch.abs(pred - true) * torch.tensor(BOX_SCALE, dtype=torch.float32)).mean()   # in pixels
    tw, th = (true[:, 2] - true[:, 0]).clamp(min=1e-3), (true[:, 3] - true[:, 1]).clamp(min=1e-3)
    size_loss = (torch.abs(cell[:, 3] - torch.log(tw)) + torch.abs(cell[:, 4] - torch.log(th))).mean()
    return obj_loss + edge_loss + size_loss


@dataclass
class Boxes:
    """Detections in one frame, in pixels (x1, y1, x2, y2) of that frame; None where nothing was found."""
    keyboard: np.ndarray | None
    left_hand: np.ndarray | None
    right_hand: np.ndarray | None

    def all(self) -> list[np.ndarray]:
        return [b for b in (self.keyboard, self.left_hand, self.right_hand) if b is not None]


def compiled_for_cpu(net: GridDetector) -> nn.Module | None:
    """The folded network's layers as a frozen TorchScript graph: oneDNN convolutions with their weights
    packed once and each ReLU fused into its convolution (eager PyTorch repacks the weights at every
    call): about twice as fast at one frame a call on one core (benchmarks/env_speed.py). None where
    TorchScript is gone (it is deprecated) or its outputs differ from eager ones beyond float precision."""
    probe = torch.rand(2, 3, FRAME_SIZE[1], FRAME_SIZE[0], generator=torch.Generator().manual_seed(0))
    eager = _Ungridded(net).eval()
    try:
        with warnings.catch_warnings(), torch.inference_mode():
            warnings.simplefilter("ignore")
            graph = torch.jit.optimize_for_inference(torch.jit.freeze(torch.jit.trace(eager, probe[:1])))
            if not torch.allclose(graph(probe), eager(probe), atol=1e-4):
                return None
    except Exception:       # noqa: BLE001 - any failure of the optional fast path leaves eager in use
        return None
    return graph


class Detector(SavedNet):
    """A trained GridDetector for frames of FRAME_SIZE."""
    kind, net_class, default_file, how_to_get = KIND, GridDetector, "detector.pt", HOW_TO_GET
    _compiled: nn.Module | bool | None = None   # None: not built yet; False: eager (no compiled graph)

    def __getstate__(self) -> dict:     # (a TorchScript graph does not pickle: rebuilt where unpickled)
        return {k: v for k, v in self.__dict__.items() if k != "_compiled"}

    def _raw(self, x: torch.Tensor) -> torch.Tensor:
        """GridDetector.forward, through the compiled graph where the network is folded for inference."""
        if not getattr(self.net, "inference_only", False):
            return self.net(x)
        if self._compiled is None:
            self._compiled = compiled_for_cpu(self.net) or False
        return as_grid(self._compiled(x)) if self._compiled is not False else self.net(x)

    @staticmethod
    def for_inference(net: GridDetector) -> GridDetector:
        """Batch norm folded into the convolutions before it (the environment runs the detector at
        every step; folding saves work there, with the same outputs to float precision)."""
        blocks = []
        for block in net.backbone:
            conv, bn = block[0], block[1]
            scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
            fused = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride, conv.padding,
                              conv.dilation, bias=True)
            with torch.no_grad():
                fused.weight.copy_(conv.weight * scale[:, None, None, None])
                fused.bias.copy_(bn.bias - bn.running_mean * scale)
            blocks.append(nn.Sequential(fused, nn.ReLU(inplace=True)))
        net.backbone = nn.Sequential(*blocks)
        net.inference_only = True
        return net.eval()

    @torch.no_grad()
    def predict_batch(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """N frames -> boxes N x 3 x 4 (fractions) and probabilities N x 3."""
        if frames.shape[1:3] != (FRAME_SIZE[1], FRAME_SIZE[0]):
            raise ValueError(f"the detector takes {FRAME_SIZE[0]}x{FRAME_SIZE[1]} frames, got "
                             f"{frames.shape[2]}x{frames.shape[1]}")
        boxes, prob = decode(self._raw(to_tensor(frames)))
        return boxes.numpy(), prob.numpy()

    def detect_batch(self, frames: np.ndarray) -> list[Boxes]:
        """N frames -> each frame's detections, in its pixels."""
        boxes, prob = self.predict_batch(frames)
        scale = np.array([frames.shape[2], frames.shape[1]] * 2)
        return [Boxes(*(b[i] * scale if p[i] > PRESENT_THRESHOLD else None for i in range(len(CLASSES))))
                for b, p in zip(boxes, prob)]

    def __call__(self, frame: np.ndarray) -> Boxes:
        return self.detect_batch(frame[None])[0]


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of boxes (..., 4) x1 y1 x2 y2."""
    ix = np.clip(np.minimum(a[..., 2], b[..., 2]) - np.maximum(a[..., 0], b[..., 0]), 0, None)
    iy = np.clip(np.minimum(a[..., 3], b[..., 3]) - np.maximum(a[..., 1], b[..., 1]), 0, None)
    inter = ix * iy
    area = lambda x: (x[..., 2] - x[..., 0]) * (x[..., 3] - x[..., 1])  # noqa: E731
    return inter / np.maximum(area(a) + area(b) - inter, 1e-9)


def train_detector(train: FrameSet, val: FrameSet, epochs: int, seed: int, width: int = 32, batch: int = 32,
                   lr: float = 3e-3, log=print) -> tuple[Detector, list[dict]]:
    """AdamW with a one-cycle schedule; returns the detector and a history of (epoch, loss, val IoU)."""
    torch.manual_seed(seed)
    net = GridDetector(width)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    x_all, b_all, p_all = to_tensor(train.frames), torch.from_numpy(train.boxes), torch.from_numpy(train.present)

    def batch_loss(idx: torch.Tensor) -> torch.Tensor:
        # Brightness/contrast jitter on top of the rendered randomisation.
        gain = torch.empty(len(idx), 1, 1, 1).uniform_(0.8, 1.2)
        bias = torch.empty(len(idx), 1, 1, 1).uniform_(-0.08, 0.08)
        return detection_loss(net((x_all[idx] * gain + bias).clamp(0, 1)), b_all[idx], p_all[idx])

    def measure() -> dict:
        iou = keyboard_iou(Detector(net), val)
        return {"val_iou_mean": float(iou.mean()), "val_iou_p05": float(np.quantile(iou, 0.05))}

    history = run_epochs(net, opt, lr, len(train), epochs, batch, np.random.default_rng(seed), batch_loss, measure,
                         "loss", log)
    return Detector(net), history


def keyboard_iou(det: Detector, frames: FrameSet, batch: int = 256) -> np.ndarray:
    """Keyboard-box IoU of every frame."""
    out = []
    for i in range(0, len(frames), batch):
        boxes, _ = det.predict_batch(frames.frames[i:i + batch])
        out.append(box_iou(boxes[:, 0], frames.boxes[i:i + batch, 0]))
    return np.concatenate(out)
