"""The table-driven square root (GG III, II.1) against the hardware's: ``jnp.sqrt`` and ``lax.rsqrt``.

``ours``: :func:`gems.numerical.fastsqrt.fast_sqrt`, jitted, on a batch of positive floats: float32 with
the gem's 16384-entry table (``compat="ieee"``), and float64 bit for bit as ``sqrt.c`` (``compat="c"``).
``peer``: ``jnp.sqrt`` (one correctly rounded hardware instruction per element, vectorised) and
``x * lax.rsqrt(x)`` (the reciprocal square root, the route GPUs favour), both jitted. ``floor``: reading the
input and writing an output of the same size.

What the rows show: the lookup costs more than the instruction it was invented to replace. In 1992 a
software square root cost tens of floating-point operations and the table lookup a few integer ones; today
``sqrt`` is one pipelined vector instruction (a few cycles per element, several elements per cycle), while
the lookup is a dozen integer operations *and a gather*, which vector units do slowly (or, on XLA:CPU, not
vectorised at all) and which needs the 64 KiB table in the cache. Agreement is checked first: every output
within the chapter's bound of the true root (``error_bound``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from benchmarks._harness import compare, copy_floor
from gems.numerical import fastsqrt as fs

SIZES = {"tiny": 10**3, "full": 10**6}


def _within_bound(table_bits, dtype, compat):
    lo, hi = fs.error_bound(table_bits, dtype, compat)

    def check(ours, peer):
        eps = np.asarray(ours, np.float64) / np.asarray(peer, np.float64) - 1
        slack = 1e-7 if np.dtype(dtype) == np.float32 else 1e-15  # the peer's own rounding (rsqrt: more)
        assert eps.min() > lo - slack and eps.max() <= hi + slack, (eps.min(), eps.max(), lo, hi)

    return check


def run(size: str = "full"):
    n = SIZES[size]
    x32 = jnp.asarray(np.exp(np.random.default_rng(0).uniform(-20, 20, n)), jnp.float32)
    ours32 = jax.jit(fs.fast_sqrt)
    sqrt = jax.jit(jnp.sqrt)
    via_rsqrt = jax.jit(lambda v: v * lax.rsqrt(v))
    rows = [
        compare("fast_sqrt float32, 2**14 table", f"{n:.0e}", lambda: ours32(x32), "jnp.sqrt",
                lambda: sqrt(x32), copy_floor((x32,), (n,), np.float32), check=_within_bound(14, jnp.float32, "ieee")),
        compare("fast_sqrt float32, 2**14 table", f"{n:.0e}", lambda: ours32(x32), "x * lax.rsqrt(x)",
                lambda: via_rsqrt(x32), copy_floor((x32,), (n,), np.float32), check=_within_bound(14, jnp.float32, "ieee")),
    ]
    with jax.enable_x64(True):
        x64 = jnp.asarray(np.exp(np.random.default_rng(1).uniform(-600, 600, n)))
        ours64 = jax.jit(lambda v: fs.fast_sqrt(v, compat="c"))
        rows.append(
            compare("fast_sqrt float64 as sqrt.c", f"{n:.0e}", lambda: ours64(x64), "jnp.sqrt (float64)",
                    lambda: sqrt(x64), copy_floor((x64,), (n,), np.float64), check=_within_bound(14, jnp.float64, "c"))
        )
    return rows


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
