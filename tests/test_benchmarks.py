"""Every benchmark runs once at tiny size, so none can rot (timings are not asserted)."""

import pytest

from benchmarks.__main__ import modules

MODULES = modules()


def test_there_are_benchmarks():
    assert MODULES


@pytest.mark.parametrize("mod", MODULES, ids=[m.__name__.split(".")[-1] for m in MODULES])
def test_benchmark_runs_at_tiny_size(mod):
    rows = mod.run("tiny")
    assert rows and all(r.ours_s > 0 and r.peer_s > 0 and r.floor_s > 0 for r in rows)
