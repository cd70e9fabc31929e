import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from gems.safe_math import safe_arccos, safe_div, safe_norm, signed_pow, sinc


def test_safe_norm_value_and_gradient_at_zero(x64):
    assert float(safe_norm(jnp.zeros(3))) == 0.0
    g = jax.grad(safe_norm)(jnp.zeros(3))
    assert np.all(np.isfinite(g)) and np.all(g == 0)
    x = jnp.array([3.0, 4.0, 12.0])
    assert float(safe_norm(x)) == pytest.approx(13.0)
    check_grads(jax.jit(safe_norm), (x,), order=2, modes=["fwd", "rev"])


def test_sinc_matches_numpy_and_is_smooth_at_zero(x64):
    x = jnp.linspace(-3, 3, 1001)
    np.testing.assert_allclose(jax.jit(sinc)(x), np.sinc(np.asarray(x) / np.pi), rtol=1e-14, atol=1e-15)
    # derivatives at 0: sinc'(0) = 0, sinc''(0) = -1/3 (one compiled function, not one per eager primitive)
    d1 = jax.jit(jax.grad(sinc))
    d2 = jax.jit(jax.grad(jax.grad(sinc)))
    assert abs(float(d1(0.0))) < 1e-12 and float(d2(0.0)) == pytest.approx(-1.0 / 3.0, rel=1e-10)
    # the switch point is seamless in value and slope
    t = float(jnp.finfo(jnp.float64).eps ** 0.25)
    x0 = jnp.array([t * (1 - 1e-9), t * (1 + 1e-9)])
    value, slope = jax.jit(jax.vmap(jax.value_and_grad(sinc)))(x0)
    x0 = np.asarray(x0)
    np.testing.assert_allclose(value, np.sin(x0) / x0, rtol=1e-15)
    np.testing.assert_allclose(slope, (x0 * np.cos(x0) - np.sin(x0)) / x0**2, rtol=1e-6)


def test_sinc_float32():
    x = jnp.linspace(-1e-3, 1e-3, 11, dtype=jnp.float32)
    y = sinc(x)
    assert y.dtype == jnp.float32 and np.all(np.abs(np.asarray(y) - 1) < 1e-6)


def test_safe_arccos_clips():
    assert float(safe_arccos(1.0000001)) == 0.0
    assert float(safe_arccos(-1.0000001)) == pytest.approx(np.pi)
    assert np.isfinite(jax.grad(safe_arccos)(1.5))


def test_signed_pow(x64):
    x = jnp.array([-8.0, -1.0, 0.0, 1.0, 8.0])
    np.testing.assert_allclose(jax.jit(signed_pow)(x, 1.0 / 3.0), [-2.0, -1.0, 0.0, 1.0, 2.0], rtol=1e-14)
    g = jax.jit(jax.vmap(jax.grad(signed_pow), in_axes=(0, None)))(x, 0.5)
    assert np.all(np.isfinite(g))
    check_grads(jax.jit(lambda t: signed_pow(t, 2.5)), (jnp.array([-0.7, 0.4]),), order=2)


def test_safe_div():
    assert float(safe_div(1.0, 0.0, fill=7.0)) == 7.0
    assert np.isfinite(jax.grad(lambda d: safe_div(1.0, d))(0.0))
