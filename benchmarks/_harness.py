"""Timing helpers shared by every benchmark.

Each benchmark times three things in one process, after warm-up, over several repeats:
``ours`` (a jitted, batched gems function), ``peer`` (scipy, scikit-image, ...) and ``floor`` (a
jitted function that merely reads the input and writes an output of the same size: no
implementation can beat it). Medians are reported; timings are never test assertions.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import jax
import numpy as np

SIZES = ("tiny", "full")


def _block(x):
    return jax.block_until_ready(x) if isinstance(x, (jax.Array, tuple, list, dict)) else x


def median_time(fn: Callable[[], object], repeats: int = 7, warmup: int = 2) -> float:
    """Median wall-clock seconds of ``fn()`` (JAX results are waited for)."""
    for _ in range(warmup):
        _block(fn())
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _block(fn())
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def copy_floor(inputs, out_shape, dtype) -> Callable[[], jax.Array]:
    """A jitted function that reads every input element and writes ``out_shape`` elements, nothing else."""

    @jax.jit
    def floor(*xs):
        s = sum(jax.numpy.sum(x) for x in xs)
        return jax.numpy.broadcast_to(s.astype(dtype), out_shape) + jax.numpy.zeros(out_shape, dtype)

    return lambda: floor(*inputs)


@dataclass
class Row:
    name: str
    size: str
    ours_s: float
    peer_name: str
    peer_s: float
    floor_s: float

    @property
    def speedup(self) -> float:
        return self.peer_s / self.ours_s

    @property
    def over_floor(self) -> float:
        return self.ours_s / self.floor_s


def compare(name, size, ours, peer_name, peer, floor, repeats=7, check=None) -> Row:
    """Time ``ours``, ``peer`` and ``floor`` (zero-argument callables); optionally ``check(ours(), peer())``."""
    if check is not None:
        check(_block(ours()), peer())
    reps = 2 if size == "tiny" else repeats
    return Row(name, size, median_time(ours, reps), peer_name, median_time(peer, reps), median_time(floor, reps))


def device() -> str:
    """The device JAX computes on, in words (``cpu: 2 cores`` or ``gpu: NVIDIA H100 80GB HBM3``)."""
    d = jax.devices()[0]
    if d.platform == "cpu":
        import os

        return f"cpu: {os.cpu_count()} cores ({jax.default_backend()} backend)"
    return f"{d.platform}: {getattr(d, 'device_kind', str(d))}"


def table(rows: list[Row]) -> str:
    head = f"{'benchmark':<38} {'size':>10} {'ours':>10} {'peer':<34} {'peer time':>10} {'speed-up':>9} {'floor':>10} {'ours/floor':>10}"
    lines = [f"ours on {device()}; peers on the CPU", head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r.name:<38} {r.size:>10} {r.ours_s * 1e3:>8.2f}ms {r.peer_name:<34} {r.peer_s * 1e3:>8.2f}ms"
            f" {r.speedup:>8.1f}x {r.floor_s * 1e3:>8.2f}ms {r.over_floor:>9.1f}x"
        )
    return "\n".join(lines)


def assert_close(atol):
    def check(a, b):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), atol=atol)

    return check
