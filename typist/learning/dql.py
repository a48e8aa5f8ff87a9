"""Deep Q-learning (Mnih et al. 2015), the paper's DQL baseline, on the discretised actions.

Q(s, .) over the 36 joint moves of `wrappers.DiscreteActions` (each arm: stay, +-x, +-y, press);
epsilon-greedy exploration with epsilon multiplied by its decay rate after every episode (the same
schedule shape as Eq. 5); the Bellman target of Eq. 3 from a target network that follows the online
one by soft updates, as the DDPG agents' targets do.
"""
from __future__ import annotations

import copy

import numpy as np
import torch
import torch.nn.functional as F

from .networks import QNetwork, soft_update, to_batch
from .wrappers import ARM_MOVES

N_ACTIONS = len(ARM_MOVES) ** 2


class DQLAgent:
    def __init__(self, cfg: dict, seed: int):
        torch.manual_seed(seed)
        self.cfg = cfg
        self.rng = np.random.default_rng(seed)
        self.q = QNetwork(N_ACTIONS, cfg["channels"], cfg["critic_hidden"])
        self.q_target = copy.deepcopy(self.q)
        self.opt = torch.optim.Adam(self.q.parameters(), lr=cfg["critic_lr"])
        self.noise = float(cfg["epsilon"])      # "noise" for the training log: epsilon here
        self.updates = 0

    def act(self, obs: np.ndarray, explore: bool) -> int:
        if explore and self.rng.random() < self.noise:
            return int(self.rng.integers(N_ACTIONS))
        with torch.no_grad():
            return int(self.q(to_batch(obs))[0].argmax())

    def end_episode(self) -> None:
        self.noise = max(self.noise * self.cfg["epsilon_decay"], self.cfg["epsilon_min"])

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        obs, nxt = to_batch(batch["obs"]), to_batch(batch["next_obs"])
        act = torch.as_tensor(batch["actions"]).long()
        with torch.no_grad():
            target = torch.as_tensor(batch["rewards"]) + torch.as_tensor(batch["discounts"]) * \
                self.q_target(nxt).max(1).values
        q = self.q(obs).gather(1, act[:, None]).squeeze(1)
        loss = F.mse_loss(q, target)
        self.opt.zero_grad()
        loss.backward()
        self.opt.step()
        soft_update(self.q_target, self.q, self.cfg["tau"])
        self.updates += 1
        return {"critic_loss": loss.item()}

    def policy_module(self) -> torch.nn.Module:
        return self.q

    def state_dict(self) -> dict:
        return {"q": self.q.state_dict(), "q_target": self.q_target.state_dict(), "opt": self.opt.state_dict(),
                "noise": self.noise, "updates": self.updates}

    def load_state_dict(self, state: dict) -> None:
        self.q.load_state_dict(state["q"])
        self.q_target.load_state_dict(state["q_target"])
        self.opt.load_state_dict(state["opt"])
        self.noise, self.updates = float(state["noise"]), int(state["updates"])
