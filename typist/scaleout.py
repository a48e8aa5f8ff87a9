"""Where independent trials run: this process, local processes (`--jobs N`), or a Ray cluster (`--ray`).

Each is used as a context manager and offers `map(fn, *iterables)`, results in the order of the
arguments (as `concurrent.futures.Executor.map`), so a bench row is the same whichever ran it.
Ray is an optional extra (`pip install -e '.[ray]'`): with RAY_ADDRESS set it joins that cluster
(every node needs typist installed, as here), otherwise it starts a local Ray with `jobs` workers.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


class ScaleOutError(RuntimeError):
    """Ray was asked for but cannot be used."""


def _call(fn, *args):
    return fn(*args)


class RayPool:
    """Trials as Ray tasks, one CPU each."""

    def __init__(self, workers: int):
        try:
            import ray
        except ImportError:
            raise ScaleOutError("--ray needs Ray: pip install -e '.[ray]'") from None
        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            address = os.environ.get("RAY_ADDRESS")
            # Worker output would reach this process's stdout, which --json keeps for its one object.
            opts = dict(log_to_driver=False, include_dashboard=False, configure_logging=True, logging_level="ERROR")
            try:
                ray.init(address=address, **opts) if address else ray.init(num_cpus=workers, **opts)
            except (ConnectionError, RuntimeError, ValueError) as e:
                raise ScaleOutError(f"could not {'join the Ray cluster at ' + address if address else 'start Ray'}: "
                                    f"{str(e).splitlines()[0] if str(e) else type(e).__name__}") from None
        self._task = ray.remote(num_cpus=1)(_call)
        self.workers = int(ray.cluster_resources().get("CPU", workers))

    def map(self, fn, *iterables):
        refs = [self._task.remote(fn, *args) for args in zip(*iterables)]
        for ref in refs:
            yield self._ray.get(ref)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self._started:
            self._ray.shutdown()


def usable_cores() -> int:
    """The cores this process may run on: its CPU affinity and its cgroup's CPU quota, where the system
    says (a container's os.cpu_count() is the host's)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    try:
        quota, period = Path("/sys/fs/cgroup/cpu.max").read_text().split()[:2]
        if quota != "max":
            cores = min(cores, max(1, int(quota) // int(period)))
    except (OSError, ValueError):
        pass
    return max(1, cores)


def trial_pool(jobs: int, ray: bool = False):
    """A context manager giving the pool for `jobs` workers, or None (run in this process). On Ray,
    `jobs` 1 asks for no particular number: a local Ray gets every core."""
    if ray:
        return RayPool(jobs if jobs > 1 else usable_cores())
    if jobs > 1:
        # Spawned, not forked: a fork of a process whose torch thread pool is running can hang.
        return ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"))
    return contextlib.nullcontext()
