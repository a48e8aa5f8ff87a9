"""Several `typist/ReferenceKeys-v0` environments in one process, observed as one batch.

A gymnasium `VectorEnv`: each step moves every environment's arms (physics and IK, one after another),
renders every environment's camera, then runs the detector and the CAE once on all the frames. One
frame a call leaves most of a convolution's time in fixed costs; a batch of N spreads them (on one
core, `benchmarks/env_speed.py`). The states are those of the environments stepped alone, to float
precision (tests/test_env.py). Ended environments reset on the next step (gymnasium's NEXT_STEP
autoreset: that step's action is ignored, its reward is 0).
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .env import ReferenceKeysEnv
from .observation import observe_batch


class BatchedReferenceKeys(gym.vector.VectorEnv):
    def __init__(self, num_envs: int, **env_kwargs):
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, not {num_envs}")
        # One detector and one CAE for all (the first environment's): the batch goes through them together.
        first = ReferenceKeysEnv(**env_kwargs)
        shared = {**env_kwargs, "detector": first.detector, "encoder": first.encoder}
        self.envs = [first] + [ReferenceKeysEnv(**shared) for _ in range(num_envs - 1)]
        self.num_envs = num_envs
        self.metadata = {**ReferenceKeysEnv.metadata, "autoreset_mode": AutoresetMode.NEXT_STEP}
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._ended = np.zeros(num_envs, bool)

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        seeds = seed if isinstance(seed, (list, tuple)) else \
            [None if seed is None else seed + i for i in range(self.num_envs)]
        infos: dict = {}
        for i, (env, s) in enumerate(zip(self.envs, seeds)):
            infos = self._add_info(infos, env.reset_world(seed=s, options=options), i)
        self._ended[:] = False
        return self._observe(), infos

    def step(self, actions):
        actions = np.asarray(actions, np.float32).reshape(self.num_envs, -1)
        rewards = np.zeros(self.num_envs)
        terminated, truncated = np.zeros(self.num_envs, bool), np.zeros(self.num_envs, bool)
        infos: dict = {}
        for i, env in enumerate(self.envs):
            if self._ended[i]:
                info = env.reset_world()
            else:
                rewards[i], terminated[i], truncated[i], info = env.step_world(actions[i])
            infos = self._add_info(infos, info, i)
        self._ended = terminated | truncated
        return self._observe(), rewards, terminated, truncated, infos

    @property
    def resetting(self) -> np.ndarray:
        """Which environments the next step resets (they ended on the last one): their actions are ignored."""
        return self._ended.copy()

    def _observe(self) -> np.ndarray:
        first = self.envs[0]
        return observe_batch([env.driver for env in self.envs], first.observation_kind, first.detector, first.encoder)

    def close_extras(self, **kwargs):
        for env in self.envs:
            env.close()
