"""Replay memory for the off-policy agents: a ring of the last `capacity` transitions.

States are kept as bytes (the observations live in [0, 1]; 1/255 steps are far below what the
networks resolve), a quarter of float32's memory, so the paper's 10,000 transitions take 55 MB.
`n_step` > 1 stores n-step returns (typist's remedy; 1 is the paper's one-step target).
"""
from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np

from ..perception.frames import CODE_SHAPE


def to_bytes(obs: np.ndarray) -> np.ndarray:
    """A state in [0, 1] stored as uint8 (the replay's and the DAgger dataset's storage)."""
    return np.clip(np.rint(np.asarray(obs) * 255), 0, 255).astype(np.uint8)


class ReplayBuffer:
    def __init__(self, capacity: int, action_shape: tuple[int, ...], gamma: float, n_step: int = 1,
                 action_dtype=np.float32, extra_dim: int = 0, obs_shape: tuple[int, ...] = CODE_SHAPE):
        self.capacity, self.gamma, self.n_step = capacity, gamma, n_step
        self.obs = np.zeros((capacity, *obs_shape), np.uint8)
        self.next_obs = np.zeros((capacity, *obs_shape), np.uint8)
        self.actions = np.zeros((capacity, *action_shape), action_dtype)
        self.rewards = np.zeros(capacity, np.float32)
        self.discounts = np.zeros(capacity, np.float32)     # gamma^k for the bootstrap, 0 at a terminal
        # A training-only critic state beside each observation (asymmetric actor-critic), if any.
        self.extra = np.zeros((capacity, extra_dim), np.float32)
        self.next_extra = np.zeros((capacity, extra_dim), np.float32)
        self.size, self.head = 0, 0
        self._pending: deque = deque()

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action, reward: float, next_obs, terminated: bool, episode_over: bool,
            extra=None, next_extra=None) -> None:
        """One environment step; `episode_over` (terminated or truncated) flushes the n-step window."""
        self._pending.append((to_bytes(obs), action, float(reward), extra))
        nxt = to_bytes(next_obs)
        if len(self._pending) == self.n_step:
            self._emit(nxt, terminated, next_extra)
        if episode_over:
            while self._pending:
                self._emit(nxt, terminated, next_extra)

    def _emit(self, next_obs: np.ndarray, terminated: bool, next_extra) -> None:
        ret = sum(p[2] * self.gamma ** k for k, p in enumerate(self._pending))
        obs, action, _, extra = self._pending.popleft()
        k = len(self._pending) + 1
        i = self.head
        self.obs[i], self.actions[i], self.rewards[i], self.next_obs[i] = obs, action, ret, next_obs
        if self.extra.shape[1]:
            self.extra[i], self.next_extra[i] = extra, next_extra
        self.discounts[i] = 0.0 if terminated else self.gamma ** k
        self.head = (self.head + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        idx = rng.integers(0, self.size, batch)
        return {"obs": self.obs[idx].astype(np.float32) / 255, "actions": self.actions[idx],
                "rewards": self.rewards[idx], "next_obs": self.next_obs[idx].astype(np.float32) / 255,
                "discounts": self.discounts[idx], "extra": self.extra[idx], "next_extra": self.next_extra[idx]}

    # -- checkpoints ----------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        np.savez(path, obs=self.obs[:self.size], next_obs=self.next_obs[:self.size],
                 actions=self.actions[:self.size], rewards=self.rewards[:self.size],
                 discounts=self.discounts[:self.size], extra=self.extra[:self.size],
                 next_extra=self.next_extra[:self.size], head=self.head)

    def load(self, path: str | Path) -> None:
        with np.load(path) as data:
            n = len(data["rewards"])
            for name in ("obs", "next_obs", "actions", "rewards", "discounts", "extra", "next_extra"):
                if name in data:
                    getattr(self, name)[:n] = data[name]
            self.size, self.head = n, int(data["head"])
