"""Trials fanned out over Ray give the rows one process gives (issue: runs that scale out)."""
import pytest

from typist.bench import bench_row
from typist.keyboard import builtin_keyboard
from typist.scaleout import RayPool

ray = pytest.importorskip("ray")


def _same(a, b):
    skip = {"seconds"}
    return {k: v for k, v in a.as_dict().items() if k not in skip} == {k: v for k, v in b.as_dict().items() if k not in skip}


def test_bench_rows_and_training_evaluations_on_a_local_ray_are_the_ones_of_one_process():
    # One local Ray for both: its start and its workers' imports are most of this test's time.
    from typist.learning.config import load_config
    from typist.learning.reference_policies import TrueKeyAgent
    from typist.learning.train import evaluate, make_agent, make_env
    kb = builtin_keyboard("E")
    local_row = bench_row(kb, "E", "scripted", 2, 5, randomize=True)         # --jobs 1: in this process
    cfg = {**load_config("dql"), "max_steps": 4, "start": "fit"}     # (the calibrated start: tests/test_env.py)
    agent = make_agent(cfg, seed=3)             # untrained: whatever it does, both must see the same
    env = make_env(cfg)
    try:
        local_eval = evaluate(env, agent, per_keyboard=1)
        local_ceiling = evaluate(env, TrueKeyAgent(env), per_keyboard=1)      # the trainer's test ceiling
    finally:
        env.close()
    with RayPool(2) as pool:
        assert pool.workers == 2
        ray_row = bench_row(kb, "E", "scripted", 2, 5, pool=pool, randomize=True)
        ray_eval = evaluate(None, agent, per_keyboard=1, pool=pool, cfg=cfg)
        ray_ceiling = evaluate(None, TrueKeyAgent(None), per_keyboard=1, pool=pool, cfg=cfg)
    assert not ray.is_initialized()         # the pool started it, the pool stopped it
    assert _same(local_row, ray_row) and local_row.successes == 2
    assert ray_eval == local_eval and len(local_eval["per_keyboard"]) == 7
    assert ray_ceiling == local_ceiling
