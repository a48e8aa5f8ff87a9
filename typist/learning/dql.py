"""Deep Q-learning (Mnih et al. 2015), the paper's DQL baseline, on the discretised actions.

Q(s, .) over the 36 joint moves of `wrappers.DiscreteActions` (each arm: stay, +-x, +-y, press);
epsilon-greedy exploration with epsilon multiplied by its decay rate after every episode (the same
schedule shape as Eq. 5); the Bellman target of Eq. 3 from a target network that follows the online
one by soft updates, as the DDPG agents' targets do.

The paper's state is the image alone; on it, the first version pressed with one arm and then
repeated that same joint action for the rest of the episode, the other arm never pressing (0% on every
keyboard): the image after a press looks like the image before it, so the action that was best before
is still the greedy one. configs/dql.yaml's remedies (models/dql.md measures each):
  `press_state`  the Q-network also sees, per arm, whether it has made its press;
  `time_state`   and the fraction of the episode's 30 steps used, the 30th step's end then a terminal
                 in the targets (without both, an arm that can still press later looks as well off
                 moving on as pressing now: the time limit is invisible, and bootstrapped past);
  `double_q`     Double DQN's target (van Hasselt et al. 2016): the online network picks the next
                 action, the target network values it (the max of noisy values overestimates).
  `reward_clip`  rewards above it are clipped to it, and `huber` the TD error's gradient at 1, as Mnih
                 et al. 2015 do (Eq. 8 pays 100 for a press 1 mm off and 1 for one 10 mm off: the
                 values of such heavy-tailed returns are overestimated through the max);
Both states are the controller's own record of what it commanded, which the robot has too.
"""
from __future__ import annotations

import copy

import numpy as np
import torch
import torch.nn.functional as F

from ..robot_model import ARMS
from .networks import QNetwork, controller_inputs, soft_update, to_batch
from .wrappers import ARM_MOVES

N_ACTIONS = len(ARM_MOVES) ** 2


class DQLAgent:
    def __init__(self, cfg: dict, seed: int):
        torch.manual_seed(seed)
        self.cfg = cfg
        self.rng = np.random.default_rng(seed)
        # Which of the environment's controller state (arms pressed, steps used) the Q-network sees.
        self.state_index = [*(range(len(ARMS)) if cfg.get("press_state") else ()),
                            *((len(ARMS),) if cfg.get("time_state") else ())]
        self.uses_controller_state = bool(self.state_index)
        self.double_q = bool(cfg.get("double_q", False))
        self.q = QNetwork(N_ACTIONS, cfg["channels"], cfg["critic_hidden"], self.state_index)
        self.q_target = copy.deepcopy(self.q)
        self.opt = torch.optim.Adam(self.q.parameters(), lr=cfg["critic_lr"])
        self.noise = float(cfg["epsilon"])      # "noise" for the training log: epsilon here
        self.updates = 0

    def act(self, obs: np.ndarray, explore: bool, controller_state=None) -> int:
        if explore and self.rng.random() < self.noise:
            return int(self.rng.integers(N_ACTIONS))
        with torch.no_grad():
            return int(self.q(to_batch(obs), controller_inputs(self.q, controller_state))[0].argmax())

    def end_episode(self) -> None:
        self.noise = max(self.noise * self.cfg["epsilon_decay"], self.cfg["epsilon_min"])

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        obs, nxt = to_batch(batch["obs"]), to_batch(batch["next_obs"])
        act = torch.as_tensor(batch["actions"]).long()
        with torch.no_grad():
            nxt_state = controller_inputs(self.q, batch["next_extra"])
            values = self.q_target(nxt, nxt_state)
            if self.double_q:
                best = self.q(nxt, nxt_state).argmax(1, keepdim=True)
                next_value = values.gather(1, best).squeeze(1)
            else:
                next_value = values.max(1).values
            target = torch.as_tensor(batch["rewards"]) + torch.as_tensor(batch["discounts"]) * next_value
        q = self.q(obs, controller_inputs(self.q, batch["extra"])).gather(1, act[:, None]).squeeze(1)
        # Mnih et al. 2015 clip the TD error's gradient at 1: the Huber loss.
        loss = F.smooth_l1_loss(q, target) if self.cfg.get("huber") else F.mse_loss(q, target)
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
