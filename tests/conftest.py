"""Fixtures shared by the unit tests."""

import jax
import pytest


@pytest.fixture
def x64():
    """Run the test body with 64-bit floats enabled, and restore the previous setting afterwards."""
    with jax.enable_x64(True):
        yield


@pytest.fixture(params=["float32", "float64"])
def dtype(request):
    """Parametrise a test over both float widths (float64 inside an x64 block)."""
    if request.param == "float64":
        with jax.enable_x64(True):
            yield jax.numpy.float64
    else:
        yield jax.numpy.float32
