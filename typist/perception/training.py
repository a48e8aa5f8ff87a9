"""The training loop the detector and the CAE share: seeded mini-batches, a one-cycle learning rate,
and a measurement on held-out frames after every epoch."""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np
import torch


def run_epochs(net: torch.nn.Module, optimizer: torch.optim.Optimizer, lr: float, n: int, epochs: int, batch: int,
               rng: np.random.Generator, batch_loss: Callable[[torch.Tensor], torch.Tensor],
               measure: Callable[[], dict], loss_name: str, log) -> list[dict]:
    """Train `net` for `epochs` passes over `n` samples in an order drawn from `rng`; `batch_loss(index)`
    is the loss of one mini-batch, `measure()` the held-out figures (run with the net in eval mode).
    Returns one row per epoch: {"epoch", loss_name, **measure(), "seconds"}."""
    sched = torch.optim.lr_scheduler.OneCycleLR(optimizer, max_lr=lr, total_steps=epochs * math.ceil(n / batch),
                                                pct_start=0.15)
    history = []
    for epoch in range(epochs):
        net.train()
        total, start = 0.0, time.perf_counter()
        order = rng.permutation(n)
        for i in range(0, n, batch):
            index = torch.from_numpy(order[i:i + batch])
            loss = batch_loss(index)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            sched.step()
            total += float(loss.detach()) * len(index)
        net.eval()
        row = {"epoch": epoch + 1, loss_name: total / n, **measure()}
        row["seconds"] = time.perf_counter() - start
        history.append(row)
        log(row)
    return history
