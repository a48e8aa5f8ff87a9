"""DDPG (Lillicrap et al. 2015) as the paper runs it (its Table 1), with typist's optional remedies.

The paper's HDDPG is this agent on the "hddpg" state (ROI x CAE code); its DDPG baseline is the
same agent on raw pixels. One update per environment step: critic to the one-step target
y = r + gamma * Q'(s', mu'(s')), actor along dQ/da, soft target updates with tau. Exploration
(Eq. 5): Gaussian noise added to the actor's action, its scale multiplied by the decay rate r_d after
every episode.

Remedies, all off in the paper's configuration (see learning/configs/): `twin_q` (TD3's clipped
double Q, target-policy smoothing and delayed actor updates), `augment_shift` (DrQ's random shift of
the state by up to that many cells, on both s and s'), the replay's `n_step` returns, and
`asymmetric_critic`: the critic learns on the simulator's low-dimensional truth (each fingertip's offset
from its key, whether the arm has pressed: the environment's `info["critic_state"]`) while the actor,
the only part that is shipped and runs on the robot, still sees only the camera's state.
"""
from __future__ import annotations

import copy

import numpy as np
import torch
import torch.nn.functional as F

from .actions import HIGH, LOW
from .networks import Actor, Critic, StateCritic, soft_update, to_batch


def random_shift(x: torch.Tensor, pad: int, gen: torch.Generator) -> torch.Tensor:
    """DrQ's augmentation: pad by replicating the border, crop back at a random offset per sample."""
    n, _, h, w = x.shape
    padded = F.pad(x, (pad, pad, pad, pad), mode="replicate")
    dx = torch.randint(0, 2 * pad + 1, (n,), generator=gen).tolist()
    dy = torch.randint(0, 2 * pad + 1, (n,), generator=gen).tolist()
    return torch.stack([padded[i, :, dy[i]:dy[i] + h, dx[i]:dx[i] + w] for i in range(n)])


class DDPGAgent:
    def __init__(self, cfg: dict, seed: int):
        torch.manual_seed(seed)
        self.cfg = cfg
        self.rng = np.random.default_rng(seed)
        self.gen = torch.Generator().manual_seed(seed)
        self.actor = Actor(cfg["channels"])
        self.asymmetric = bool(cfg["asymmetric_critic"])
        self.critics = [StateCritic(6, cfg["critic_hidden"]) if self.asymmetric else Critic(cfg["channels"], cfg["critic_hidden"])
                        for _ in range(2 if cfg["twin_q"] else 1)]
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_targets = [copy.deepcopy(c) for c in self.critics]
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg["actor_lr"])
        self.critic_opt = torch.optim.Adam([p for c in self.critics for p in c.parameters()], lr=cfg["critic_lr"])
        self.noise = float(cfg["noise_sigma"])
        self.updates = 0

    # -- acting ---------------------------------------------------------------------------------
    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        with torch.no_grad():
            action = self.actor(to_batch(obs))[0].numpy()
        if explore:     # Eq. 5: mu'(s) = mu(s) + eps, eps ~ N(0, sigma_i)
            action = action + self.rng.normal(0.0, self.noise, action.shape).astype(np.float32)
        return np.clip(action, LOW, HIGH)

    def end_episode(self) -> None:
        """Eq. 5's decay: eps_{i+1} = r_d * eps_i (down to a floor)."""
        self.noise = max(self.noise * self.cfg["noise_decay"], self.cfg["noise_min"])

    # -- learning -------------------------------------------------------------------------------
    def _aug(self, x: torch.Tensor) -> torch.Tensor:
        pad = int(self.cfg["augment_shift"])
        return random_shift(x, pad, self.gen) if pad > 0 else x

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        cfg = self.cfg
        obs, nxt = self._aug(to_batch(batch["obs"])), self._aug(to_batch(batch["next_obs"]))
        # What the critic judges: the image state, or (asymmetric) the training-time truth.
        c_obs, c_nxt = (torch.as_tensor(batch["extra"]), torch.as_tensor(batch["next_extra"])) if self.asymmetric \
            else (obs, nxt)
        act = torch.as_tensor(batch["actions"])
        rew, disc = torch.as_tensor(batch["rewards"]), torch.as_tensor(batch["discounts"])
        with torch.no_grad():
            next_act = self.actor_target(nxt)
            if cfg["twin_q"]:   # TD3's target-policy smoothing
                noise = (torch.randn(next_act.shape, generator=self.gen) * cfg["target_noise"]).clamp(
                    -cfg["target_noise_clip"], cfg["target_noise_clip"])
                next_act = torch.max(torch.min(next_act + noise, torch.as_tensor(HIGH)), torch.as_tensor(LOW))
            next_q = torch.stack([t(c_nxt, next_act) for t in self.critic_targets]).min(0).values
            target = rew + disc * next_q
        critic_loss = sum(F.mse_loss(c(c_obs, act), target) for c in self.critics)
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.critic_opt.step()
        self.updates += 1
        stats = {"critic_loss": critic_loss.item()}
        if self.updates % (cfg["policy_delay"] if cfg["twin_q"] else 1) == 0:
            actor_loss = -self.critics[0](c_obs, self.actor(obs)).mean()
            self.actor_opt.zero_grad()
            actor_loss.backward()
            self.actor_opt.step()
            soft_update(self.actor_target, self.actor, cfg["tau"])
            for t, c in zip(self.critic_targets, self.critics):
                soft_update(t, c, cfg["tau"])
            stats["actor_loss"] = actor_loss.item()
        return stats

    # -- what gets saved ------------------------------------------------------------------------
    def policy_module(self) -> torch.nn.Module:
        return self.actor

    def state_dict(self) -> dict:
        return {"actor": self.actor.state_dict(), "actor_target": self.actor_target.state_dict(),
                "critics": [c.state_dict() for c in self.critics],
                "critic_targets": [c.state_dict() for c in self.critic_targets],
                "actor_opt": self.actor_opt.state_dict(), "critic_opt": self.critic_opt.state_dict(),
                "noise": self.noise, "updates": self.updates}

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.actor_target.load_state_dict(state["actor_target"])
        for c, s in zip(self.critics, state["critics"]):
            c.load_state_dict(s)
        for c, s in zip(self.critic_targets, state["critic_targets"]):
            c.load_state_dict(s)
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.noise, self.updates = float(state["noise"]), int(state["updates"])
