"""Tests of gems.numerical.interval (GG III, II.4): containment against exact rationals and mpmath.iv,
the special cases, the three-valued predicates, interval Newton, the first-root finder, the book's
three-digit example, and reference models of two defects of the gem's interval.C."""

from __future__ import annotations

import decimal
import struct
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gems.numerical import interval as iv

# ---------------------------------------------------------------------------------------------------
# helpers


def _random_floats(rng, n, dtype):
    """Floats of every magnitude: random sign, mantissa and exponent (subnormals, huge values), plus specials."""
    info = np.finfo(dtype)
    emin, emax = int(np.log2(info.smallest_subnormal)), int(info.maxexp)
    e = rng.integers(emin, emax, n)
    m = rng.uniform(1.0, 2.0, n)
    x = np.ldexp(m, e).astype(np.float64)
    x = np.where(rng.random(n) < 0.5, -x, x)
    # a third of the values at moderate magnitudes, so that sums and products mix in range
    mod = rng.random(n) < 0.35
    x[mod] = rng.normal(0, 4, mod.sum())
    specials = np.array([0.0, -0.0, info.smallest_subnormal, -info.smallest_subnormal, info.smallest_normal,
                         -info.smallest_normal, info.max, -info.max, 1.0, -1.0], np.float64)
    k = rng.integers(0, len(specials), n)
    sp = rng.random(n) < 0.12
    x[sp] = specials[k[sp]]
    return x.astype(dtype)


def _pairs(rng, n, dtype):
    a, b = _random_floats(rng, n, dtype), _random_floats(rng, n, dtype)
    # a third of the intervals are points, a third narrow
    pt = rng.random(n) < 0.3
    b[pt] = a[pt]
    return np.minimum(a, b), np.maximum(a, b)


def _le(x, q):
    """x <= q for a float x (maybe infinite) and a Fraction q."""
    x = float(x)
    if np.isinf(x):
        return x < 0
    return Fraction(x) <= q


def _ge(x, q):
    x = float(x)
    if np.isinf(x):
        return x > 0
    return Fraction(x) >= q


def _F(x):
    return Fraction(float(x))


@jax.jit
def _all_ops(a, b, c, d):
    x, y = iv.Interval(a, b), iv.Interval(c, d)
    return dict(
        add=iv.add(x, y), sub=iv.sub(x, y), mul=iv.mul(x, y), div=iv.div(x, y), sqrt=iv.sqrt(x),
        sq=iv.power(x, 2), cube=iv.power(x, 3), p5=iv.power(x, 5),
    )


def _check_contains(res, i, exact_values, what):
    lo, hi = res.lo[i], res.hi[i]
    q_lo, q_hi = min(exact_values), max(exact_values)
    assert _le(lo, q_lo) and _ge(hi, q_hi), f"{what}: [{lo!r}, {hi!r}] misses [{float(q_lo)!r}, {float(q_hi)!r}]"


# ---------------------------------------------------------------------------------------------------
# containment against exact rationals, float32 and float64


@pytest.mark.parametrize("n", [1500])
def test_every_operation_contains_the_exact_rational_result(dtype, n):
    rng = np.random.default_rng(11 if dtype == jnp.float32 else 12)
    a, b = _pairs(rng, n, np.dtype(dtype.dtype if hasattr(dtype, "dtype") else dtype))
    c, d = _pairs(rng, n, a.dtype)
    # the constructor moves subnormal endpoints outward; the originals stay the exact operands
    x, y = iv.interval(a, b), iv.interval(c, d)
    out = jax.tree.map(np.asarray, _all_ops(x.lo, x.hi, y.lo, y.hi))
    checked = {k: 0 for k in out}
    tiny = float(np.finfo(a.dtype).smallest_normal)
    for i in range(n):
        A, B, C, D = _F(a[i]), _F(b[i]), _F(c[i]), _F(d[i])
        _check_contains(out["add"], i, [A + C, B + D], "add")
        _check_contains(out["sub"], i, [A - D, B - C], "sub")
        _check_contains(out["mul"], i, [A * C, A * D, B * C, B * D], "mul")
        checked["add"] += 1
        checked["sub"] += 1
        checked["mul"] += 1
        if C > 0 or D < 0:
            _check_contains(out["div"], i, [A / C, A / D, B / C, B / D], "div")
            checked["div"] += 1
        for key, k in (("sq", 2), ("cube", 3), ("p5", 5)):
            vals = [A**k, B**k] + ([Fraction(0)] if (k % 2 == 0 and A < 0 < B) else [])
            _check_contains(out[key], i, vals, key)
            checked[key] += 1
        if B >= 0:
            lo, hi = out["sqrt"].lo[i], out["sqrt"].hi[i]
            assert lo >= 0 and _F(lo) ** 2 <= max(A, Fraction(0)) and (np.isinf(hi) or _F(hi) ** 2 >= B), (a[i], b[i], lo, hi)
            checked["sqrt"] += 1
        else:  # empty, unless the constructor moved a negative subnormal upper bound out to -0
            assert np.isnan(out["sqrt"].lo[i]) or (b[i] > -tiny and out["sqrt"].hi[i] == 0)
        # tightness where nothing under- or overflows: at most 1 ulp beyond the correctly rounded bound
        if all(tiny < abs(v) < 1e30 for v in (a[i], b[i], c[i], d[i])):
            for key, q in (("add", A + C), ("mul", min(A * C, A * D, B * C, B * D))):
                lo = out[key].lo[i]
                if 2 * tiny < abs(float(q)) < 1e30:
                    assert _F(lo) >= q - 2 * _F(np.spacing(np.abs(lo))), (key, lo, float(q))
    assert min(checked.values()) > n // 3


def test_flush_to_zero_is_handled(dtype):
    """XLA:CPU flushes subnormal results and reads subnormal inputs as zero; the module must still contain."""
    info = jnp.finfo(dtype)
    s = np.asarray(info.smallest_subnormal, dtype)
    big = np.asarray(2.0 ** (info.maxexp // 2), dtype)
    x = iv.mul(iv.interval(s, s), iv.interval(big, big))
    true = _F(s) * _F(big)
    assert _le(x.lo, true) and _ge(x.hi, true) and float(x.hi) > 0
    t = np.asarray(info.smallest_normal, dtype)
    y = iv.mul(iv.point(t), iv.point(np.asarray(0.75, dtype)))  # subnormal true result, flushed to 0
    assert float(y.lo) <= 0 < float(y.hi) and _ge(y.hi, _F(t) * Fraction(3, 4))
    z = iv.sub(iv.point(t * np.asarray(1.5, dtype)), iv.point(t))  # 0.5 tiny: subnormal, flushed
    assert _ge(z.hi, _F(t) / 2) and float(z.lo) <= 0
    # the module never makes a subnormal endpoint
    w = iv.div(iv.interval(t, 2 * t), iv.point(np.asarray(3.0, dtype)))
    for e in (w.lo, w.hi):
        v = float(e)
        assert v == 0 or abs(v) >= float(t)


def test_overflow_gives_the_largest_finite_lower_bound(dtype):
    m = np.asarray(jnp.finfo(dtype).max, dtype)
    x = iv.mul(iv.point(m), iv.point(np.asarray(2.0, dtype)))
    assert float(x.lo) == float(m) and float(x.hi) == np.inf
    y = iv.add(iv.point(-m), iv.point(-m))
    assert float(y.lo) == -np.inf and float(y.hi) == -float(m)


def test_signed_zeros_and_exact_results_are_not_widened(dtype):
    z = np.asarray(-0.0, dtype)
    x = iv.mul(iv.interval(z, 0.0), iv.interval(1.0, 2.0))
    assert float(x.lo) == 0 and float(x.hi) == 0
    y = iv.add(iv.interval(1.0, 2.0), iv.interval(z, z))
    assert (float(y.lo), float(y.hi)) == (1.0, 2.0)
    w = iv.sub(iv.point(np.asarray(3.0, dtype)), iv.point(np.asarray(3.0, dtype)))
    assert (float(w.lo), float(w.hi)) == (0.0, 0.0)
    # a denominator [-0, 1] is a denominator [0, 1]: the half-line [1, inf]
    q, flag = iv.div_checked(iv.interval(1.0, 2.0), iv.interval(z, 1.0))
    assert bool(flag) and float(q.lo) <= 1.0 and float(q.hi) == np.inf and float(q.lo) > 0.99
    # a product with an inexact result is widened by one ulp on each side, never more
    p = iv.mul(iv.point(np.asarray(1 / 3, dtype)), iv.point(np.asarray(3.0, dtype)))
    r = np.asarray(np.asarray(1 / 3, dtype) * np.asarray(3.0, dtype), dtype)
    assert float(p.lo) == float(np.nextafter(r, np.asarray(-np.inf, dtype)))
    assert float(p.hi) == float(np.nextafter(r, np.asarray(np.inf, dtype)))


def test_against_mpmath_iv(x64):
    """Ours contains mpmath.iv's 53-bit outward-rounded result, and is at most one ulp wider on each side."""
    from mpmath import iv as mpiv
    from mpmath import mp

    rng = np.random.default_rng(5)
    n = 300
    a, b = np.sort(rng.normal(0, 10, (2, n)) * 10.0 ** rng.integers(-8, 8, (2, n)), axis=0)
    c, d = np.sort(rng.normal(0, 10, (2, n)) * 10.0 ** rng.integers(-8, 8, (2, n)), axis=0)
    out = jax.tree.map(np.asarray, _all_ops(jnp.asarray(a), jnp.asarray(b), jnp.asarray(c), jnp.asarray(d)))

    def frac(t):  # an mpf tuple (sign, mantissa, exponent, bitcount), exactly
        sign, man, exp, _ = t
        assert man or exp == 0, "no infinities expected here"
        return (-1) ** sign * Fraction(man) * Fraction(2) ** exp

    old = mp.prec
    mpiv.prec = 53
    try:
        for i in range(n):
            X, Y = mpiv.mpf([float(a[i]), float(b[i])]), mpiv.mpf([float(c[i]), float(d[i])])
            pairs = [("add", X + Y), ("sub", X - Y), ("mul", X * Y), ("sq", X**2), ("cube", X**3)]
            if c[i] > 0 or d[i] < 0:
                pairs.append(("div", X / Y))
            for key, r in pairs:  # ours rounds once per operation, so cube (two products) is left out of the width check
                rlo, rhi = frac(r._mpi_[0]), frac(r._mpi_[1])
                lo, hi = out[key].lo[i], out[key].hi[i]
                assert _F(lo) <= rlo and _F(hi) >= rhi, (key, i)
                if key != "cube":
                    assert _F(np.nextafter(lo, np.inf)) >= rlo, (key, "too wide below")
                    assert _F(np.nextafter(hi, -np.inf)) <= rhi, (key, "too wide above")
    finally:
        mpiv.prec = 53
        mp.prec = old


# ---------------------------------------------------------------------------------------------------
# division by an interval containing zero, special values, bad input


def test_division_by_an_interval_containing_zero_is_defined_and_flagged():
    cases = [  # numerator, denominator, expected (lo, hi) or "empty"
        ((1.0, 2.0), (-1.0, 1.0), (-np.inf, np.inf)),
        ((1.0, 2.0), (0.0, 4.0), (0.25, np.inf)),  # finite bounds are quotients, widened by one ulp
        ((1.0, 2.0), (-4.0, 0.0), (-np.inf, -0.25)),
        ((-2.0, -1.0), (0.0, 4.0), (-np.inf, -0.25)),
        ((-2.0, -1.0), (-4.0, 0.0), (0.25, np.inf)),
        ((-1.0, 1.0), (0.0, 4.0), (-np.inf, np.inf)),
        ((1.0, 2.0), (0.0, 0.0), "empty"),
        ((0.0, 2.0), (0.0, 0.0), (-np.inf, np.inf)),
    ]
    for (a, b), (c, d), want in cases:
        q, flag = iv.div_checked(iv.interval(a, b), iv.interval(c, d))
        assert bool(flag)
        if want == "empty":
            assert bool(iv.is_empty(q))
        else:
            widened = [float(np.nextafter(np.float32(w), np.float32(-np.inf if k == 0 else np.inf))) if np.isfinite(w) else w
                       for k, w in enumerate(want)]
            assert (float(q.lo), float(q.hi)) == tuple(widened), ((a, b), (c, d), q)
    q, flag = iv.div_checked(iv.interval(1.0, 2.0), iv.interval(2.0, 4.0))
    assert not bool(flag) and float(q.lo) <= 0.25 and float(q.hi) >= 1.0 and float(q.hi) - float(q.lo) < 0.7500003


def test_unbounded_intervals():
    x = iv.mul(iv.interval(0.0, 1.0), iv.interval(1.0, np.inf))  # 0 * inf counts as 0
    assert (float(x.lo), float(x.hi)) == (0.0, np.inf)
    y = iv.add(iv.entire(), iv.interval(1.0, 2.0))
    assert (float(y.lo), float(y.hi)) == (-np.inf, np.inf)
    assert float(iv.midpoint(iv.entire())) == 0.0


def test_nan_endpoints_mean_empty_and_propagate():
    e = iv.interval(np.nan, np.nan)
    one = iv.interval(1.0, 2.0)
    for r in (iv.add(e, one), iv.mul(iv.interval(0.0, 0.0), e), iv.div(one, e), iv.sqrt(e), iv.power(e, 2)):
        assert bool(iv.is_empty(r))
    for pred in (iv.less, iv.less_equal, iv.equal, iv.contains):
        assert int(pred(e, one)) == iv.UNKNOWN
    assert bool(iv.is_empty(iv.intersect(iv.interval(0.0, 1.0), iv.interval(2.0, 3.0))))
    assert bool(iv.is_empty(iv.sqrt(iv.interval(-2.0, -1.0))))
    h = iv.hull(e, one)
    assert (float(h.lo), float(h.hi)) == (1.0, 2.0)


def test_bad_input_raises_outside_jit_and_not_inside():
    with pytest.raises(ValueError, match="lower endpoint above upper"):
        iv.interval(2.0, 1.0)
    with pytest.raises(ValueError, match="lower endpoint above upper"):
        iv.add(iv.Interval(jnp.array([0.0, 3.0]), jnp.array([1.0, 2.0])), 1.0)
    with pytest.raises(ValueError, match=r"\+inf"):
        iv.interval(np.inf, np.inf)
    with pytest.raises(ValueError, match="integer"):
        iv.power(iv.interval(1.0, 2.0), 2.5)
    with pytest.raises(ValueError, match="t_lo < t_hi"):
        iv.first_root(lambda t: t, lambda t: t, 1.0, 0.0)
    # under jit the values are tracers: no exception, the inverted interval is used as written
    r = jax.jit(iv.add)(iv.Interval(jnp.float32(2.0), jnp.float32(1.0)), iv.point(jnp.float32(0.0)))
    assert float(r.lo) == 2.0


def test_pytree_jit_vmap_batches():
    x = iv.interval(jnp.linspace(-2.0, 1.0, 7), jnp.linspace(-1.0, 3.0, 7))
    y = iv.interval(jnp.linspace(0.5, 2.0, 7), jnp.linspace(1.0, 4.0, 7))
    leaves = jax.tree.leaves(x)
    assert len(leaves) == 2 and isinstance(x, iv.Interval)
    eager = iv.div(iv.mul(x, y), y)
    jitted = jax.jit(lambda p, q: iv.div(iv.mul(p, q), q))(x, y)
    mapped = jax.vmap(lambda p, q: iv.div(iv.mul(p, q), q))(x, y)
    for r in (jitted, mapped):
        np.testing.assert_array_equal(r.lo, eager.lo)
        np.testing.assert_array_equal(r.hi, eager.hi)
    assert eager.lo.dtype == jnp.float32


# ---------------------------------------------------------------------------------------------------
# predicates, isotony, subdistributivity


def test_three_valued_predicates_against_brute_force():
    ends = np.arange(-2, 3)
    ivs = [(a, b) for a in ends for b in ends if a <= b]
    grid = np.linspace(-2, 2, 81)
    A = np.array([[p[0] for p in ivs]] * len(ivs))
    X = iv.interval(jnp.asarray(A.T.ravel(), jnp.float32), jnp.asarray(np.array([[p[1] for p in ivs]] * len(ivs)).T.ravel(), jnp.float32))
    Y = iv.interval(jnp.asarray(A.ravel(), jnp.float32), jnp.asarray(np.array([[p[1] for p in ivs]] * len(ivs)).ravel(), jnp.float32))
    got = {name: np.asarray(f(X, Y)) for name, f in
           [("lt", iv.less), ("le", iv.less_equal), ("eq", iv.equal), ("in", iv.contains)]}
    k = 0
    for (a, b) in ivs:
        for (c, d) in ivs:
            s = grid[(grid >= a) & (grid <= b)]
            t = grid[(grid >= c) & (grid <= d)]
            rel = {"lt": s[:, None] < t[None], "le": s[:, None] <= t[None], "eq": s[:, None] == t[None]}
            for name, r in rel.items():
                want = iv.TRUE if r.all() else iv.FALSE if not r.any() else iv.UNKNOWN
                assert got[name][k] == want, (name, (a, b), (c, d))
            inside = (t >= a) & (t <= b)  # contains(X, Y): the unknown point of Y lies in X
            want = iv.TRUE if inside.all() else iv.FALSE if not inside.any() else iv.UNKNOWN
            assert got["in"][k] == want, ("in", (a, b), (c, d))
            k += 1
    assert int(iv.contains(iv.interval(0.0, 1.0), 0.5)) == iv.TRUE
    assert bool(iv.certainly(iv.TRUE)) and bool(iv.possibly(iv.UNKNOWN)) and not bool(iv.possibly(iv.FALSE))


def test_inclusion_isotony_on_nested_intervals():
    rng = np.random.default_rng(3)
    n = 2000
    a, b = np.sort(rng.normal(0, 3, (2, n)), axis=0).astype(np.float32)
    c, d = np.sort(rng.normal(0, 3, (2, n)), axis=0).astype(np.float32)
    sh = rng.uniform(0, 1, (4, n)).astype(np.float32)
    a2, b2 = a + sh[0] * (b - a) * 0.4, b - sh[1] * (b - a) * 0.4  # A' subset of A
    c2, d2 = c + sh[2] * (d - c) * 0.4, d - sh[3] * (d - c) * 0.4
    big = _all_ops(jnp.asarray(a), jnp.asarray(b), jnp.asarray(c), jnp.asarray(d))
    small = _all_ops(jnp.asarray(a2), jnp.asarray(b2), jnp.asarray(c2), jnp.asarray(d2))
    for key in ("add", "sub", "mul", "div", "sq", "cube"):
        ok = (np.asarray(big[key].lo) <= np.asarray(small[key].lo)) & (np.asarray(small[key].hi) <= np.asarray(big[key].hi))
        assert ok.all(), key


def test_subdistributivity_holds_and_distributivity_fails():
    A, B, C = iv.interval(-1.0, 1.0), iv.interval(1.0, 1.0), iv.interval(-1.0, -1.0)
    left = iv.mul(A, iv.add(B, C))
    right = iv.add(iv.mul(A, B), iv.mul(A, C))
    assert (float(left.lo), float(left.hi)) == (0.0, 0.0)
    assert float(right.lo) <= -2.0 and float(right.hi) >= 2.0 and float(iv.width(right)) < 4.00001  # [-2, 2], one ulp wider
    rng = np.random.default_rng(4)
    e = np.sort(rng.normal(0, 2, (6, 500)).reshape(3, 2, 500), axis=1).astype(np.float32)
    A, B, C = (iv.interval(e[i, 0], e[i, 1]) for i in range(3))
    left, right = iv.mul(A, iv.add(B, C)), iv.add(iv.mul(A, B), iv.mul(A, C))
    # exact interval arithmetic gives A(B + C) inside AB + AC; rounding can add a few ulps to either side
    slack = 4 * np.spacing(np.maximum(np.abs(np.asarray(right.lo)), np.abs(np.asarray(right.hi))))
    assert np.all((np.asarray(right.lo) - slack <= np.asarray(left.lo)) & (np.asarray(left.hi) <= np.asarray(right.hi) + slack))
    assert np.mean(np.asarray(iv.width(left)) < 0.999 * np.asarray(iv.width(right))) > 0.3  # often strictly inside
    # and x - x is not [0, 0]: subtraction is not the inverse of addition
    d = iv.sub(iv.interval(1.0, 2.0), iv.interval(1.0, 2.0))
    assert float(d.lo) <= -1.0 and float(d.hi) >= 1.0 and float(iv.width(d)) < 2.00001


# ---------------------------------------------------------------------------------------------------
# interval Newton


def _sqrt2_f(x):
    return iv.sub(iv.power(x, 2), 2.0)


def _sqrt2_df(x):
    return iv.mul(2.0, x)


def test_interval_newton_encloses_sqrt2_tightly(dtype):
    x0 = iv.interval(np.asarray(1.0, dtype), np.asarray(2.0, dtype))
    x, empty, steps = jax.jit(lambda x: iv.newton(_sqrt2_f, _sqrt2_df, x))(x0)
    lo, hi = _F(x.lo), _F(x.hi)
    assert not bool(empty) and lo**2 < 2 < hi**2
    assert float(x.hi) <= float(np.nextafter(np.nextafter(x.lo, dtype(np.inf)), dtype(np.inf)))  # <= 2 ulps wide
    assert int(steps) <= 8


def test_interval_newton_proves_absence_and_misprinted_form_does_not_contract(x64):
    x, empty, _ = iv.newton(_sqrt2_f, _sqrt2_df, iv.interval(2.0, 3.0))
    assert bool(empty)  # x^2 - 2 has no zero in [2, 3]: property 2 of the gem (p. 64)
    # the OCR'd form X_{n+1} = m - F(X_n) / F'(m), no intersection: the width never shrinks
    X = iv.interval(1.0, 2.0)
    for _ in range(20):
        m = iv.point(iv.midpoint(X))
        X = iv.sub(m, iv.div(_sqrt2_f(X), _sqrt2_df(m)))
    assert float(iv.width(X)) >= 1.0 and bool(iv.contains(X, np.sqrt(2.0)) == iv.TRUE)


def test_newton_without_outward_rounding_ends_inverted(x64):
    """Moore's iteration in plain round-to-nearest arithmetic: the 'interval' crosses over itself."""
    lo, hi = 1.0, 2.0
    inverted = False
    for _ in range(60):
        m = 0.5 * (lo + hi)
        fm = m * m - 2.0
        d_lo, d_hi = 2 * lo, 2 * hi
        q = [fm / d_lo, fm / d_hi]
        n_lo, n_hi = m - max(q), m - min(q)
        lo, hi = max(lo, n_lo), min(hi, n_hi)
        if lo > hi:
            inverted = True
            break
    assert inverted, (lo, hi)


# ---------------------------------------------------------------------------------------------------
# first root along a ray, vs exact roots and numpy.roots


def _poly_first_root(lo, hi, t0, t1):
    c = iv.Interval(lo, hi)
    dc = iv.derivative_coeffs(c)
    return iv.first_root(lambda t: iv.horner(c, t), lambda t: iv.horner(dc, t), t0, t1)


_poly_batch = jax.jit(jax.vmap(_poly_first_root))
_N_RAYS = 600  # the quartic and torus tests share this batch size, hence one compilation


def test_no_root_is_ever_lost_on_random_quartics(x64):
    """Quartics with dyadic roots k/8 (exact coefficients): the first root in [t0, t1] is always enclosed."""
    rng = np.random.default_rng(8)
    n = _N_RAYS
    roots = rng.integers(-24, 25, (n, 4)) / 8.0
    roots[: n // 10, 1] = roots[: n // 10, 0]  # some double roots: tangencies
    coeffs = np.stack([np.poly(r) for r in roots])
    t0 = rng.integers(-24, 0, n) / 8.0 - 1 / 16
    t1 = t0 + rng.integers(8, 40, n) / 8.0
    enc, status = _poly_batch(jnp.asarray(coeffs), jnp.asarray(coeffs), jnp.asarray(t0), jnp.asarray(t1))
    lo, hi, status = np.asarray(enc.lo), np.asarray(enc.hi), np.asarray(status)
    assert np.mean(status == iv.GAVE_UP) < 0.03  # only at multiple roots (checked below), and said so
    simple_total = simple_cert = 0
    for i in range(n):
        inside = np.sort(roots[i][(roots[i] >= t0[i]) & (roots[i] <= t1[i])])
        if inside.size == 0:
            assert status[i] == iv.NO_ROOT, (i, roots[i], t0[i], t1[i], status[i])
            continue
        first = inside[0]
        if np.sum(roots[i] == first) == 1:  # a simple first root: certified to ~1e-11, or (rarely) undecided
            assert status[i] in (iv.CERTIFIED, iv.POSSIBLE, iv.GAVE_UP), (i, status[i])  # never NO_ROOT
            simple_total += 1
            if status[i] == iv.CERTIFIED:
                simple_cert += 1
                assert lo[i] <= first <= hi[i] and hi[i] - lo[i] <= 1e-11 * max(abs(first), 1.0), i
            elif status[i] == iv.POSSIBLE:  # an undecided box never lies to the right of the first zero
                assert lo[i] <= first, (i, first, lo[i])
        else:  # a multiple first root (a tangency): never certified, never "no root"
            assert status[i] in (iv.POSSIBLE, iv.GAVE_UP), (i, status[i])
            if status[i] == iv.POSSIBLE:
                assert lo[i] <= first <= hi[i] or hi[i] < first, (i, first, lo[i], hi[i])
    # interval Newton with the extended (two-piece) step and epsilon-inflation certifies every simple first
    # root (measured: 486 of 486; plain bisection with the strict test N(T) ⊆ T managed 455)
    assert np.mean(status == iv.CERTIFIED) > 0.5 and simple_cert == simple_total


def _torus_coeffs(o, d, R, r):
    """Quartic coefficients of |o + t d|^2 ... for the torus (x^2+y^2+z^2+R^2-r^2)^2 = 4R^2(x^2+y^2),
    computed in interval arithmetic from the exact ray data (so the polynomial encloses the true one)."""
    P = lambda v: iv.point(v)
    dot = lambda u, v, k: iv.add(iv.add(iv.mul(P(u[0]), P(v[0])), iv.mul(P(u[1]), P(v[1]))),
                                 iv.mul(P(u[2]), P(v[2])) if k == 3 else iv.point(jnp.zeros_like(u[0])))
    A, B2, Cc = dot(d, d, 3), dot(o, d, 3), dot(o, o, 3)
    B = iv.mul(2.0, B2)
    C = iv.add(Cc, iv.sub(iv.power(P(R), 2), iv.power(P(r), 2)))
    Pq, Q2, S = dot(d, d, 2), dot(o, d, 2), dot(o, o, 2)
    k = iv.mul(4.0, iv.power(P(R), 2))
    c4 = iv.power(A, 2)
    c3 = iv.mul(iv.mul(2.0, A), B)
    c2 = iv.sub(iv.add(iv.power(B, 2), iv.mul(iv.mul(2.0, A), C)), iv.mul(k, Pq))
    c1 = iv.sub(iv.mul(iv.mul(2.0, B), C), iv.mul(k, iv.mul(2.0, Q2)))
    c0 = iv.sub(iv.power(C, 2), iv.mul(k, S))
    cs = [c4, c3, c2, c1, c0]
    return iv.Interval(jnp.stack([c.lo for c in cs], -1), jnp.stack([c.hi for c in cs], -1))


def test_ray_torus_first_hit_matches_numpy_roots(x64):
    rng = np.random.default_rng(9)
    n = _N_RAYS
    R, r = 1.0, 0.4
    o = np.stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), np.full(n, 3.0)], -1)
    target = rng.uniform(-1.6, 1.6, (n, 3)) * np.array([1, 1, 0.3])
    d = target - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    c = jax.jit(jax.vmap(lambda o_, d_: _torus_coeffs(o_, d_, jnp.float64(R), jnp.float64(r))))(jnp.asarray(o), jnp.asarray(d))
    enc, status = _poly_batch(c.lo, c.hi, jnp.zeros(n), jnp.full(n, 10.0))
    lo, hi, status = np.asarray(enc.lo), np.asarray(enc.hi), np.asarray(status)
    hits = 0
    for i in range(n):
        x, y, z = o[i]
        dx, dy, dz = d[i]
        A, B, C = 1.0, 2 * (x * dx + y * dy + z * dz), x * x + y * y + z * z + R * R - r * r
        k = 4 * R * R
        poly = [A * A, 2 * A * B, B * B + 2 * A * C - k * (dx * dx + dy * dy), 2 * B * C - k * 2 * (x * dx + y * dy),
                C * C - k * (x * x + y * y)]
        rt = np.roots(poly)
        real = np.sort(rt[(np.abs(rt.imag) < 1e-9) & (rt.real > 0) & (rt.real < 10)].real)
        if status[i] == iv.CERTIFIED:
            hits += 1
            assert real.size and lo[i] - 1e-9 <= real[0] <= hi[i] + 1e-9, (i, real, lo[i], hi[i])
            assert hi[i] - lo[i] < 1e-9
            # the hit point lies on the torus
            p = o[i] + real[0] * d[i]
            assert abs((p @ p + R * R - r * r) ** 2 - 4 * R * R * (p[0] ** 2 + p[1] ** 2)) < 1e-6
        elif status[i] == iv.NO_ROOT:  # a proof of a miss: numpy finds no real root in (0, 10) either
            assert real.size == 0, (i, real)
        else:  # grazing rays
            assert status[i] in (iv.POSSIBLE, iv.GAVE_UP)
    assert hits > n // 4 and np.sum(status == iv.NO_ROOT) > n // 10
    assert np.sum(status == iv.GAVE_UP) <= 2, np.sum(status == iv.GAVE_UP)  # at most a grazing ray or two


def test_ray_sphere_first_hit_is_the_near_side():
    # |o + t d|^2 - 1 with o = (0, 0, -3), d = (0, 0, 1): roots 2 and 4
    c = iv.interval(jnp.array([1.0, -6.0, 8.0]))
    dc = iv.derivative_coeffs(c)
    find = jax.jit(lambda a, b, k: iv.first_root(lambda t: iv.horner(c, t), lambda t: iv.horner(dc, t), a, b, max_steps=k))
    root, status = find(0.0, 10.0, 400)
    assert int(status) == iv.CERTIFIED and float(root.lo) <= 2.0 <= float(root.hi)
    root, status = find(2.5, 10.0, 400)
    assert int(status) == iv.CERTIFIED and float(root.lo) <= 4.0 <= float(root.hi)
    root, status = find(4.5, 10.0, 400)
    assert int(status) == iv.NO_ROOT and bool(iv.is_empty(root))
    # running out of steps is reported as such, never as "no root"
    root, status = find(0.0, 10.0, 2)
    assert int(status) == iv.GAVE_UP


# ---------------------------------------------------------------------------------------------------
# the book's three-digit example (p. 61 and p. 63)


class _D3:
    """Three-significant-digit decimal intervals with floor/ceiling rounding (an independent reference)."""

    def __init__(self, lo, hi=None):
        self.lo, self.hi = decimal.Decimal(lo), decimal.Decimal(hi if hi is not None else lo)

    @staticmethod
    def _r(v, mode):
        return decimal.Context(prec=3, rounding=mode).plus(v)

    def _mk(self, lo, hi):
        out = _D3(0)
        out.lo, out.hi = self._r(lo, decimal.ROUND_FLOOR), self._r(hi, decimal.ROUND_CEILING)
        return out

    def __sub__(self, o):
        return self._mk(self.lo - o.hi, self.hi - o.lo)

    def __mul__(self, o):
        p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi]
        return self._mk(min(p), max(p))

    def __truediv__(self, o):
        assert o.lo > 0 or o.hi < 0
        with decimal.localcontext() as ctx:
            ctx.prec = 50
            p = [self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi]
        return self._mk(min(p), max(p))

    def pair(self):
        return (self.lo, self.hi)


def _det(a, b, c, d):
    return a * d - b * c


def test_book_three_digit_example():
    r3 = lambda v: decimal.Context(prec=3, rounding=decimal.ROUND_HALF_EVEN).plus(decimal.Decimal(v))
    # exact solution
    x_true = Fraction(1, 1) / Fraction(9999, 10000)
    y_true = Fraction(9998, 10000) / Fraction(9999, 10000)
    assert round(float(x_true), 4) == 1.0001 and round(float(y_true), 5) == 0.9999
    # Gaussian elimination without pivoting in 3-digit rounded arithmetic: y = 1.00, x = 0.00
    m = r3(decimal.Decimal(1) / decimal.Decimal("0.000100"))
    a22 = r3(decimal.Decimal("1.00") - r3(m * decimal.Decimal("1.00")))
    b2 = r3(decimal.Decimal("2.00") - r3(m * decimal.Decimal("1.00")))
    y = r3(b2 / a22)
    x = r3(r3(decimal.Decimal("1.00") - r3(decimal.Decimal("1.00") * y)) / decimal.Decimal("0.000100"))
    assert (y, x) == (decimal.Decimal("1.00"), decimal.Decimal("0"))
    # Cramer's rule in 3-digit interval arithmetic, point data
    a11, a12, a21, a22_, b1, b2_ = (_D3(v) for v in ("0.000100", "1.00", "1.00", "1.00", "1.00", "2.00"))
    den = _det(a11, a12, a21, a22_)
    X = _det(b1, a12, b2_, a22_) / den
    Y = _det(a11, b1, a21, b2_) / den
    D = decimal.Decimal
    assert X.pair() == (D("1.00"), D("1.01")) and Y.pair() == (D("0.999"), D("1.01"))
    # the printed x numerator |1.00 0.000100; 2.00 1.00| gives x near -1
    Xbad = _det(b1, _D3("0.000100"), b2_, a22_) / den
    assert Xbad.lo < -0.99 and Xbad.hi < -0.99
    # with half-unit input intervals
    h = lambda v, e: _D3(decimal.Decimal(v) - decimal.Decimal(e), decimal.Decimal(v) + decimal.Decimal(e))
    a11, a12, a21, a22_ = h("0.000100", "0.0000005"), h("1.00", "0.005"), h("1.00", "0.005"), h("1.00", "0.005")
    b1, b2_ = h("1.00", "0.005"), h("2.00", "0.005")
    den = _det(a11, a12, a21, a22_)
    X, Y = _det(b1, a12, b2_, a22_) / den, _det(a11, b1, a21, b2_) / den
    assert X.pair() == (D("0.941"), D("1.05")) and Y.pair() == (D("0.969"), D("1.04"))
    # the printed X = [0.980, 1.03], Y = [0.989, 1.02] contain the solution but are neither of these
    assert Fraction("0.980") <= x_true <= Fraction("1.03") and Fraction("0.989") <= y_true <= Fraction("1.02")


# ---------------------------------------------------------------------------------------------------
# reference models of the gem's interval.C (as the design notes describe it)


def _helpx_model(v: float, little_endian: bool) -> float:
    """interval.C's helpx_: the double viewed as two 32-bit words w[0], w[1]; w[1] incremented, carry into
    w[0], the loop index unsigned (so `i >= 0` never ends it). Written for big-endian SPARC, where w[1] is
    the low word."""
    order = "<" if little_endian else ">"
    raw = bytearray(struct.pack(order + "d", v))
    words = [int.from_bytes(raw[0:4], "little" if little_endian else "big"),
             int.from_bytes(raw[4:8], "little" if little_endian else "big")]
    i = 1
    while True:  # for (unsigned i = 1; i >= 0; i--): the condition is always true
        if i > 1:
            raise IndexError("unsigned loop index wrapped around: write outside the double")
        words[i] = (words[i] + 1) & 0xFFFFFFFF
        if words[i] != 0:
            break
        i = (i - 1) & 0xFFFFFFFF
    endian = "little" if little_endian else "big"
    raw = words[0].to_bytes(4, endian) + words[1].to_bytes(4, endian)
    return struct.unpack(order + "d", bytes(raw))[0]


def test_c_helpx_bumps_the_wrong_word_on_little_endian_and_ours_moves_one_ulp(x64):
    one_ulp = np.nextafter(1.0, 2.0)
    assert _helpx_model(1.0, little_endian=False) == one_ulp
    bumped = _helpx_model(1.0, little_endian=True)
    assert bumped == 1.0 + 2.0**-20  # 2^32 ulps: the interval is 4 billion times too wide
    assert (bumped - 1.0) / (one_ulp - 1.0) == 2.0**32
    with pytest.raises(IndexError):
        _helpx_model(struct.unpack(">d", b"\xff" * 8)[0], little_endian=False)  # the all-ones word pair
    x = iv.add(iv.point(1.0), iv.point(2.0**-60))  # rounds to 1, widened by exactly one ulp
    assert float(x.hi) == one_ulp and float(x.lo) == 1.0 - 2.0**-53


def _c_divide_model(a, b, c, d):
    """interval.C's division: complains only when an endpoint of the divisor is exactly 0, then goes on
    with [a, b] * [1/d, 1/c]."""
    if c == 0 or d == 0:
        print("division by an interval containing zero")  # and continues
    p = [a / d, a / c, b / d, b / c] if (c != 0 and d != 0) else [np.nan]
    return min(p), max(p)


def test_c_division_accepts_minus_one_to_one_and_loses_the_quotient():
    lo, hi = _c_divide_model(1.0, 2.0, -1.0, 1.0)
    assert (lo, hi) == (-2.0, 2.0) and not (lo <= 1.5 / 0.1 <= hi)  # 15 is a quotient it misses
    q, flag = iv.div_checked(iv.interval(1.0, 2.0), iv.interval(-1.0, 1.0))
    assert bool(flag) and int(iv.contains(q, 15.0)) == iv.TRUE
