"""Trials fanned out over Ray give the rows one process gives (issue: runs that scale out)."""
import pytest

from typist.bench import bench_row
from typist.keyboard import builtin_keyboard
from typist.scaleout import RayPool

ray = pytest.importorskip("ray")


def _same(a, b):
    skip = {"seconds"}
    return {k: v for k, v in a.as_dict().items() if k not in skip} == {k: v for k, v in b.as_dict().items() if k not in skip}


def test_a_bench_row_on_a_local_ray_is_the_row_of_one_process():
    kb = builtin_keyboard("E")
    local = bench_row(kb, "E", "scripted", 2, 5, randomize=True)         # --jobs 1: in this process
    with RayPool(2) as pool:
        assert pool.workers == 2
        on_ray = bench_row(kb, "E", "scripted", 2, 5, pool=pool, randomize=True)
    assert not ray.is_initialized()         # the pool started it, the pool stopped it
    assert _same(local, on_ray) and local.successes == 2


def test_training_evaluations_on_a_local_ray_are_the_ones_of_one_process():
    from typist.learning.config import load_config
    from typist.learning.train import evaluate, make_agent, make_env
    cfg = {**load_config("dql"), "max_steps": 4, "start": "fit"}     # (the calibrated start: tests/test_env.py)
    agent = make_agent(cfg, seed=3)             # untrained: whatever it does, both must see the same
    env = make_env(cfg)
    try:
        local = evaluate(env, agent, per_keyboard=1)
    finally:
        env.close()
    with RayPool(2) as pool:
        on_ray = evaluate(None, agent, per_keyboard=1, pool=pool, cfg=cfg)
    assert on_ray == local and len(local["per_keyboard"]) == 7
