"""The agents' networks, all on the (1, 40, 68) state.

The actor is the paper's Table 2: two 5x5 stride-2 convolutions without padding (40x68 -> 18x32 ->
7x14), flattened (98 values with one channel) and one fully connected layer to the 6 actions, ReLU
inside; x/y come out through tanh (a move of at most one step), press through a sigmoid ([0, 1], a
press at >= 0.5). `channels` widens both convolutions for typist's own variants; 1 is Table 2. `in_channels` is 2 for
the "fovea" state (one image per arm); `hidden` adds a layer before the output (typist's student).

The critic and the DQL Q-network use the same trunk ("of matching size"); the critic takes the action
in beside the flattened features, one hidden layer, one value out. The Q-network gives one value per
discrete action.
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..perception.frames import CODE_SHAPE

ACTIONS = 6


def conv_trunk(channels: int, in_channels: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(in_channels, channels, 5, stride=2), nn.ReLU(),
                         nn.Conv2d(channels, channels, 5, stride=2), nn.ReLU(), nn.Flatten())


def trunk_size(channels: int) -> int:
    h, w = CODE_SHAPE
    for _ in range(2):
        h, w = (h - 5) // 2 + 1, (w - 5) // 2 + 1
    return channels * h * w


class Actor(nn.Module):
    def __init__(self, channels: int = 1, in_channels: int = 1, hidden: int = 0, extra_inputs: int = 0):
        super().__init__()
        self.config = {"channels": channels, "in_channels": in_channels, "hidden": hidden,
                       **({"extra_inputs": extra_inputs} if extra_inputs else {})}
        self.in_channels, self.extra_inputs = in_channels, extra_inputs
        self.trunk = conv_trunk(channels, in_channels)
        # Table 2: flatten -> fully connected to the 6 actions; `hidden` > 0 puts one ReLU layer between.
        # `extra_inputs` values (a student's travel_state) join the flattened features.
        size = trunk_size(channels) + extra_inputs
        self.head = nn.Linear(size, ACTIONS) if not hidden else nn.Sequential(
            nn.Linear(size, hidden), nn.ReLU(), nn.Linear(hidden, ACTIONS))

    def forward(self, obs: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        features = self.trunk(obs)
        if self.extra_inputs:
            if extra is None:
                raise ValueError(f"this actor takes {self.extra_inputs} values beside the image")
            features = torch.cat([features, extra.to(features.dtype).reshape(len(features), -1)], dim=1)
        raw = self.head(features).view(-1, 2, 3)         # per arm: x, y, press
        out = torch.cat([torch.tanh(raw[..., :2]), torch.sigmoid(raw[..., 2:])], dim=-1)
        return out.reshape(-1, ACTIONS)


class Critic(nn.Module):
    def __init__(self, channels: int = 1, hidden: int = 64):
        super().__init__()
        self.config = {"channels": channels, "hidden": hidden}
        self.trunk = conv_trunk(channels)
        self.head = nn.Sequential(nn.Linear(trunk_size(channels) + ACTIONS, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.head(torch.cat([self.trunk(obs), action], dim=1)).squeeze(1)


class StateCritic(nn.Module):
    """A critic on a low-dimensional training-time state instead of the image (asymmetric actor-critic,
    Pinto et al. 2018): it exists only during training; the actor it teaches still sees only the camera."""

    def __init__(self, state_dim: int = 6, hidden: int = 256):
        super().__init__()
        self.config = {"state_dim": state_dim, "hidden": hidden}
        self.net = nn.Sequential(nn.Linear(state_dim + ACTIONS, hidden), nn.ReLU(), nn.Linear(hidden, hidden),
                                 nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([state, action], dim=1)).squeeze(1)


class QNetwork(nn.Module):
    """`state_index`: which values of the controller's own state (the environment's
    `controller_state`: per arm whether it has made its press, then the fraction of the steps used)
    join the image's features before the hidden layer; none for the image alone. Without them a state
    before a press and after one look alike (a 2 mm move is a tenth of a pixel): see learning.dql."""

    def __init__(self, actions: int = 36, channels: int = 1, hidden: int = 64, state_index: list[int] = ()):
        super().__init__()
        self.state_index = list(state_index)
        self.config = {"actions": actions, "channels": channels, "hidden": hidden, "state_index": self.state_index}
        self.trunk = conv_trunk(channels)
        self.head = nn.Sequential(nn.Linear(trunk_size(channels) + len(self.state_index), hidden), nn.ReLU(),
                                  nn.Linear(hidden, actions))

    def forward(self, obs: torch.Tensor, controller: torch.Tensor | None = None) -> torch.Tensor:
        features = self.trunk(obs)
        if self.state_index:
            if controller is None:
                raise ValueError("this Q-network takes the controller's state beside the image")
            features = torch.cat([features, controller.to(features.dtype)], dim=1)
        return self.head(features)


def controller_inputs(net: nn.Module, state) -> torch.Tensor | None:
    """The part of a controller state (N x 3 or 3: left pressed, right pressed, steps used) a network
    takes beside the image; None for a network on the image alone (or no state given)."""
    if not getattr(net, "state_index", None) or state is None:
        return None
    x = torch.as_tensor(np.asarray(state, np.float32))
    return x.reshape(-1, x.shape[-1])[:, net.state_index]


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """target <- tau * source + (1 - tau) * target (the paper's target-network update)."""
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.mul_(1 - tau).add_(s, alpha=tau)


def to_batch(obs, in_channels: int = 1) -> torch.Tensor:
    """(N, [C,] 40, 68) or ([C,] 40, 68) array in [0, 1] -> (N, C, 40, 68) float tensor."""
    x = torch.as_tensor(obs, dtype=torch.float32)
    return x.reshape(-1, in_channels, *CODE_SHAPE)
