import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gems._validate import as_float, check_integer, check_trailing_shape, check_values, is_concrete


def test_as_float_promotes_and_rejects():
    assert jnp.issubdtype(as_float([1, 2]).dtype, jnp.floating)
    assert as_float(np.float32(1)).dtype == jnp.float32
    with pytest.raises(ValueError, match="real"):
        as_float(np.array([1 + 2j]))
    with pytest.raises(ValueError, match="array-like"):
        as_float(object())


def test_check_trailing_shape_message():
    check_trailing_shape(jnp.zeros((5, 4)), (4,))
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 4\), got \(5, 3\)"):
        check_trailing_shape(jnp.zeros((5, 3)), (4,), "q")
    with pytest.raises(ValueError):
        check_trailing_shape(jnp.zeros(()), (3, 3))


def test_check_values_only_on_concrete_arrays():
    with pytest.raises(ValueError, match="positive"):
        check_values(lambda a: a > 0, jnp.array([1.0, -1.0]), "must be positive")
    check_values(lambda a: a > 0, jnp.array([1.0, np.nan]), "NaN passes through")

    @jax.jit
    def f(x):
        assert not is_concrete(x)
        check_values(lambda a: a > 0, x, "never raised under jit")
        return x

    np.testing.assert_array_equal(f(jnp.array([-1.0])), [-1.0])


def test_check_integer():
    check_integer(3)
    check_integer(np.array([1.0, -2.0]))
    with pytest.raises(ValueError, match="integer"):
        check_integer(0.5)
    with pytest.raises(ValueError, match="integer"):
        jax.jit(lambda k: (check_integer(k), k)[1])(1.0)
