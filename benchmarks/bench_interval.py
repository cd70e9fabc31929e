"""Interval arithmetic (GG III, II.4): ours vs ``mpmath.iv`` on a batch of interval products and quotients.

``ours``: :func:`gems.numerical.interval.mul` and :func:`~gems.numerical.interval.div`, jitted, float64,
on a batch of intervals (one call for the whole batch; every endpoint rounded to nearest, then stepped one
ulp outward on its bits). ``peer``: ``mpmath.iv`` at 53 bits, the same operations one interval at a time
in Python (mpmath rounds each endpoint directly in the right direction). Agreement is checked on every
element: ours must contain mpmath's interval and be at most one ulp wider on each side. ``floor``: reading
the four endpoint arrays and writing two.

The gem's "slower than real arithmetic by roughly a factor of 3" (p. 63) is the ratio of ours to a plain
float64 product; the notebook prints it for information. Against mpmath the batch wins by orders of
magnitude: that is the cost of Python-level objects, not of interval arithmetic.
"""

from __future__ import annotations

from fractions import Fraction

import jax
import numpy as np

from benchmarks._harness import compare, copy_floor
from gems.numerical import interval as iv

SIZES = {"tiny": 200, "full": 20_000}


def _frac(t):
    sign, man, exp, _ = t
    return (-1) ** sign * Fraction(man) * Fraction(2) ** exp


def _check(ours, peer):
    lo, hi = (np.asarray(ours.lo), np.asarray(ours.hi))
    assert lo.shape == (len(peer),)
    for i, r in enumerate(peer):
        rlo, rhi = _frac(r._mpi_[0]), _frac(r._mpi_[1])
        assert Fraction(float(lo[i])) <= rlo and Fraction(float(hi[i])) >= rhi, i
        assert Fraction(float(np.nextafter(lo[i], np.inf))) >= rlo and Fraction(float(np.nextafter(hi[i], -np.inf))) <= rhi, i


def run(size: str = "full"):
    from mpmath import iv as mpiv

    n = SIZES[size]
    rng = np.random.default_rng(0)
    with jax.enable_x64(True):
        a, b = np.sort(rng.normal(0, 10, (2, n)), axis=0)
        c, d = np.sort(rng.uniform(0.5, 4.0, (2, n)), axis=0)
        x, y = iv.interval(a, b), iv.interval(c, d)
        xs = [mpiv.mpf([float(p), float(q)]) for p, q in zip(a, b)]
        ys = [mpiv.mpf([float(p), float(q)]) for p, q in zip(c, d)]
        mul = jax.jit(iv.mul)
        div = jax.jit(iv.div)
        mpiv.prec = 53
        rows = [
            compare("interval product (float64)", f"{n:.0e}", lambda: mul(x, y), "mpmath.iv, 53 bits",
                    lambda: [p * q for p, q in zip(xs, ys)], copy_floor((a, b, c, d), (2, n), np.float64), check=_check),
            compare("interval quotient (float64)", f"{n:.0e}", lambda: div(x, y), "mpmath.iv, 53 bits",
                    lambda: [p / q for p, q in zip(xs, ys)], copy_floor((a, b, c, d), (2, n), np.float64), check=_check),
        ]
    return rows


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
