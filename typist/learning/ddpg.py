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

For typist's `fovea-rl` (configs/fovea-rl.yaml) the same agent runs on the "fovea" state (one image
per arm, so a 2-channel actor with a hidden layer), may start from another policy's actor
(`init_actor`, a model file such as the DAgger student's), lets the critic learn alone for its first
`actor_warmup_updates` updates so a fresh critic does not drag a good actor off, keeps the actor near
the replay's actions with TD3+BC's regulariser (`bc_weight`, Fujimoto & Gu 2021), and makes each press
a yes/no decision at full force (`full_press`).
"""
from __future__ import annotations

import copy

import numpy as np
import torch
import torch.nn.functional as F

from ..model_files import load_model, model_path
from ..policies import POLICY_KIND
from .actions import HIGH, LOW, full_force
from .networks import Actor, Critic, StateCritic, soft_update, to_batch
from .observation import observation_channels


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
        self.in_channels = observation_channels(cfg["observation"])
        self.actor = Actor(cfg["channels"], self.in_channels, cfg.get("hidden", 0))
        if cfg.get("init_actor"):
            # A relative path names a file in models/ (e.g. fovea.pt, the DAgger student).
            data = load_model(model_path(cfg["init_actor"]), POLICY_KIND, "check init_actor in the config")
            self.actor.load_state_dict(data["state_dict"])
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
            action = self.actor(to_batch(obs, self.in_channels))[0].numpy()
        if explore:     # Eq. 5: mu'(s) = mu(s) + eps, eps ~ N(0, sigma_i)
            action = action + self.rng.normal(0.0, self.noise, action.shape).astype(np.float32)
        action = np.clip(action, LOW, HIGH)
        return full_force(action) if self.cfg.get("full_press") else action

    def end_episode(self) -> None:
        """Eq. 5's decay: eps_{i+1} = r_d * eps_i (down to a floor)."""
        self.noise = max(self.noise * self.cfg["noise_decay"], self.cfg["noise_min"])

    # -- learning -------------------------------------------------------------------------------
    def _aug(self, x: torch.Tensor) -> torch.Tensor:
        pad = int(self.cfg["augment_shift"])
        return random_shift(x, pad, self.gen) if pad > 0 else x

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        cfg = self.cfg
        obs = self._aug(to_batch(batch["obs"], self.in_channels))
        nxt = self._aug(to_batch(batch["next_obs"], self.in_channels))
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
        if self.updates % (cfg["policy_delay"] if cfg["twin_q"] else 1) == 0 \
                and self.updates > cfg.get("actor_warmup_updates", 0):
            pi = self.actor(obs)
            q = self.critics[0](c_obs, pi)
            if cfg.get("bc_weight", 0):     # TD3+BC: stay near the replay's actions, Q normalised by its scale
                lam = cfg["bc_weight"] / q.abs().mean().detach().clamp(min=1e-6)
                actor_loss = -lam * q.mean() + F.mse_loss(pi, act)
            else:
                actor_loss = -q.mean()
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
