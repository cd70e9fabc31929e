"""Pool allocation (GG III, II.2): variable-length output under ``jit`` with an arena vs NumPy growing a list.

The job: a particle system of ``steps`` steps, each emitting a data-dependent number (0 to ``K``) of 3-D
particles; the result is all particles in emission order. ``ours``: :func:`gems.numerical.arena.push` in a
jitted ``lax.scan`` (the arena is the carry, preallocated for the worst case, float32). ``peer``: NumPy in a
Python loop, (a) appending each step's particles to a list and concatenating at the end (the usual way to grow an
array), (b) the gem's idea in NumPy, a preallocated array and an index. Both compute the same float32 particles;
the check compares them (to 1e-5: XLA and NumPy evaluate ``cos``/``sin`` with different polynomials). ``floor``:
writing the full buffer once.

Where the time goes in ours: per step a handful of scalar operations, the ``K`` candidate particles (two
transcendental functions each) and a scatter of ``K`` rows whose indices past ``count`` are dropped; XLA keeps the
buffer in place across steps. The peers pay Python's interpreter and NumPy's per-call overhead per step, which is
why the gap is large and grows with the number of steps, not with the amount of data.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from benchmarks._harness import compare, copy_floor
from gems.numerical import arena as ar

K = 8
SIZES = {"tiny": 200, "full": 20_000}


def _particles(t, xp):
    i = xp.arange(K, dtype=np.float32)
    ang = np.float32(0.01) * (t % 100) + np.float32(0.7) * i  # small: cos/sin agree to ~1e-7
    return xp.stack([xp.cos(ang), xp.sin(ang), np.float32(0.001) * t + 0 * i], axis=1)


def _emitter(steps):
    @jax.jit
    def emit(counts):
        def step(arena, x):
            t, c = x
            return ar.push(arena, _particles(t.astype(jnp.float32), jnp), c)

        arena, _ = lax.scan(step, ar.create(steps * K, (3,)), (jnp.arange(steps), counts))
        return arena

    return emit


def _numpy_list(counts):
    return np.concatenate([_particles(np.float32(t), np)[:c] for t, c in enumerate(counts)])


def _numpy_bump(counts):
    buf, top = np.empty((len(counts) * K, 3), np.float32), 0
    for t, c in enumerate(counts):
        buf[top : top + c] = _particles(np.float32(t), np)[:c]
        top += c
    return buf[:top]


def _check(arena, peer):
    top = int(arena.top)
    assert int(arena.status) == 0, "the arena overflowed"
    assert top == len(peer), (top, len(peer))
    np.testing.assert_allclose(np.asarray(arena.buf[:top]), peer, atol=1e-5)


def run(size: str = "full"):
    steps = SIZES[size]
    counts = np.random.default_rng(0).integers(0, K + 1, steps).astype(np.int32)
    emit = _emitter(steps)
    dcounts = jnp.asarray(counts)
    floor = copy_floor((dcounts,), (steps * K, 3), np.float32)
    return [
        compare("particle emission, arena + lax.scan", f"{steps} steps", lambda: emit(dcounts),
                "NumPy list.append + concatenate", lambda: _numpy_list(counts), floor, check=_check),
        compare("particle emission, arena + lax.scan", f"{steps} steps", lambda: emit(dcounts),
                "NumPy preallocated + index (loop)", lambda: _numpy_bump(counts), floor, check=_check),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
