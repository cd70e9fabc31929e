"""Tests for gems.transform.superquadric (GG III.8, Barr): closed forms against independent references.

References used: the gem's two tables of special shapes (12 rows, p. 143–145), an independent
Cartesian quadrature (scipy, not the gem's shell coordinates), Monte Carlo with standard errors
(with a negative control), textbook rigid-body inertias, digamma formulas for the derivatives,
scipy's Γ, and the golden values printed by the gem's C code (``sqfinal.c``).
"""

from __future__ import annotations

import math
import zlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate as si
import scipy.special as ss

from gems.transform import quaternion as quat
from gems.transform import superquadric as sq

PI = math.pi

# --------------------------------------------------------------------------------------------------
# the gem's tables (pp. 143–145), transcribed: V and (I11, I22, I33)/ρ as functions of a1, a2, a3, α
# --------------------------------------------------------------------------------------------------

ELLIPSOID_TABLE = {
    # name: (n, e, V, I11, I22, I33)
    "block": (0, 0,
              lambda a1, a2, a3: 8 * a1 * a2 * a3,
              lambda a1, a2, a3: 8 * a1 * a2 * a3 * (a2**2 + a3**2) / 3,
              lambda a1, a2, a3: 8 * a1 * a2 * a3 * (a1**2 + a3**2) / 3,
              lambda a1, a2, a3: 8 * a1 * a2 * (a1**2 + a2**2) * a3 / 3),
    "elliptical cylinder": (0, 1,
              lambda a1, a2, a3: 2 * PI * a1 * a2 * a3,
              lambda a1, a2, a3: PI * a1 * a2**3 * a3 / 2 + 2 * PI * a1 * a2 * a3**3 / 3,
              lambda a1, a2, a3: PI * a1**3 * a2 * a3 / 2 + 2 * PI * a1 * a2 * a3**3 / 3,
              lambda a1, a2, a3: PI * a1**3 * a2 * a3 / 2 + PI * a1 * a2**3 * a3 / 2),
    "pillow": (1, 0,
              lambda a1, a2, a3: 16 * a1 * a2 * a3 / 3,
              lambda a1, a2, a3: 64 * a1 * a2**3 * a3 / 45 + 16 * a1 * a2 * a3**3 / 15,
              lambda a1, a2, a3: 64 * a1**3 * a2 * a3 / 45 + 16 * a1 * a2 * a3**3 / 15,
              lambda a1, a2, a3: 64 * a1 * a2 * (a1**2 + a2**2) * a3 / 45),
    "ellipsoid": (1, 1,
              lambda a1, a2, a3: 4 * PI * a1 * a2 * a3 / 3,
              lambda a1, a2, a3: 4 * PI * a1 * a2 * a3 * (a2**2 + a3**2) / 15,
              lambda a1, a2, a3: 4 * PI * a1 * a2 * a3 * (a1**2 + a3**2) / 15,
              lambda a1, a2, a3: 4 * PI * a1 * a2 * (a1**2 + a2**2) * a3 / 15),
    "double pyramid": (2, 2,
              lambda a1, a2, a3: 4 * a1 * a2 * a3 / 3,
              lambda a1, a2, a3: 2 * a1 * a2 * a3 * (a2**2 + a3**2) / 15,
              lambda a1, a2, a3: 2 * a1 * a2 * a3 * (a1**2 + a3**2) / 15,
              lambda a1, a2, a3: 2 * a1 * a2 * (a1**2 + a2**2) * a3 / 15),
    "double cone": (2, 1,
              lambda a1, a2, a3: 2 * PI * a1 * a2 * a3 / 3,
              lambda a1, a2, a3: PI * a1 * a2 * a3 * (3 * a2**2 + 2 * a3**2) / 30,
              lambda a1, a2, a3: PI * a1 * a2 * a3 * (3 * a1**2 + 2 * a3**2) / 30,
              lambda a1, a2, a3: PI * a1 * a2 * (a1**2 + a2**2) * a3 / 10),
    "pinched double cone": (3, 1,
              lambda a1, a2, a3: 32 * PI * a1 * a2 * a3 / 105,
              lambda a1, a2, a3: 512 * PI * a1 * a2**3 * a3 / 15015 + 32 * PI * a1 * a2 * a3**3 / 2145,
              lambda a1, a2, a3: 512 * PI * a1**3 * a2 * a3 / 15015 + 32 * PI * a1 * a2 * a3**3 / 2145,
              lambda a1, a2, a3: 512 * PI * (a1**3 * a2 + a1 * a2**3) * a3 / 15015),
}

TOROID_TABLE = {
    "rectangular toroid": (0, 0,
              lambda a1, a2, a3, al: 32 * a1 * a2 * a3 * al,
              lambda a1, a2, a3, al: 32 * a1 * a2 * a3 * al * (2 * a2**2 + a3**2 + 2 * a2**2 * al**2) / 3,
              lambda a1, a2, a3, al: 32 * a1 * a2 * a3 * al * (2 * a1**2 + a3**2 + 2 * a1**2 * al**2) / 3,
              lambda a1, a2, a3, al: 64 * a1 * a2 * (a1**2 + a2**2) * a3 * al * (1 + al**2) / 3),
    "pineapple slice": (0, 1,
              lambda a1, a2, a3, al: 8 * PI * a1 * a2 * a3 * al,
              lambda a1, a2, a3, al: 4 * PI * a1 * a2 * a3 * al * (3 * a2**2 + 2 * a3**2 + 3 * a2**2 * al**2) / 3,
              lambda a1, a2, a3, al: 4 * PI * a1 * a2 * a3 * al * (3 * a1**2 + 2 * a3**2 + 3 * a1**2 * al**2) / 3,
              lambda a1, a2, a3, al: 4 * PI * a1 * a2 * (a1**2 + a2**2) * a3 * al * (1 + al**2)),
    "pillow toroid": (1, 0,
              lambda a1, a2, a3, al: 8 * PI * a1 * a2 * a3 * al,
              lambda a1, a2, a3, al: 2 * PI * a1 * a2 * a3 * al * (6 * a2**2 + 3 * a3**2 + 8 * a2**2 * al**2) / 3,
              lambda a1, a2, a3, al: 2 * PI * a1 * a2 * a3 * al * (6 * a1**2 + 3 * a3**2 + 8 * a1**2 * al**2) / 3,
              lambda a1, a2, a3, al: 4 * PI * a1 * a2 * (a1**2 + a2**2) * a3 * al * (3 + 4 * al**2) / 3),
    "torus": (1, 1,
              lambda a1, a2, a3, al: 2 * PI**2 * a1 * a2 * a3 * al,
              lambda a1, a2, a3, al: PI**2 * a1 * a2 * a3 * al * (3 * a2**2 + 2 * a3**2 + 4 * a2**2 * al**2) / 4,
              lambda a1, a2, a3, al: PI**2 * a1 * a2 * a3 * al * (3 * a1**2 + 2 * a3**2 + 4 * a1**2 * al**2) / 4,
              lambda a1, a2, a3, al: PI**2 * a1 * a2 * (a1**2 + a2**2) * a3 * al * (3 + 4 * al**2) / 4),
    "double cone toroid": (2, 1,
              lambda a1, a2, a3, al: 4 * PI * a1 * a2 * a3 * al,
              lambda a1, a2, a3, al: PI * a1 * a2 * a3 * al * (3 * a2**2 + 2 * a3**2 + 6 * a2**2 * al**2) / 3,
              lambda a1, a2, a3, al: PI * a1 * a2 * a3 * al * (3 * a1**2 + 2 * a3**2 + 6 * a1**2 * al**2) / 3,
              lambda a1, a2, a3, al: PI * a1 * a2 * (a1**2 + a2**2) * a3 * al * (1 + 2 * al**2)),
}


def _diag(I):
    I = np.asarray(I)
    return np.array([I[..., 0, 0], I[..., 1, 1], I[..., 2, 2]])


def _row_error(kind, name, volume, inertia, eps=0.0):
    """Worst relative difference between ``(volume, diag inertia)`` and the printed row ``name`` of the table.

    Evaluated at five random radii (and hole parameters) per row, with the row's exponents shifted by ``eps``
    where they are 0 (to see that the limit rows are approached continuously). ``volume(a, e, n)`` /
    ``inertia(a, e, n)`` for ellipsoids, ``volume(a, alpha, e, n)`` / ``inertia(a, alpha, e, n)`` for toroids.
    The table tests and their negative control both use it.
    """
    table = ELLIPSOID_TABLE if kind == "E" else TOROID_TABLE
    n, e, V, I11, I22, I33 = table[name]
    e, n = (e + eps if e == 0 else e), (n + eps if n == 0 else n)
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    worst = 0.0
    for a, al in zip(rng.uniform(0.3, 3.0, size=(5, 3)), rng.uniform(1.0, 4.0, size=5)):
        extra = () if kind == "E" else (al,)
        want = np.array([V(*a, *extra), I11(*a, *extra), I22(*a, *extra), I33(*a, *extra)])
        got = np.concatenate([[volume(a, *extra, e, n)], _diag(inertia(a, *extra, e, n))])
        worst = max(worst, float(np.max(np.abs(got / want - 1))))
    return worst


@pytest.mark.parametrize("name", list(ELLIPSOID_TABLE))
def test_ellipsoid_table_row(x64, name):
    assert _row_error("E", name, sq.ellipsoid_volume, sq.ellipsoid_inertia) < 1e-12
    # the limit rows (e or n = 0) are approached continuously: the error is O(1e-8)
    assert _row_error("E", name, sq.ellipsoid_volume, sq.ellipsoid_inertia, eps=1e-8) < 1e-7


@pytest.mark.parametrize("name", list(TOROID_TABLE))
def test_toroid_table_row(x64, name):
    assert _row_error("T", name, sq.toroid_volume, sq.toroid_inertia) < 1e-12
    assert _row_error("T", name, sq.toroid_volume, sq.toroid_inertia, eps=1e-8) < 1e-7


def _mutant_ellipsoids():
    """Plausible slips in the ellipsoid formulas, each written with the module's own building blocks."""
    xb = sq.xbeta

    def moments_i3_slip(a, e, n):  # i3 with i1's north-south factor B(2n, n/2) instead of B(n, 3n/2)
        i = sq.ellipsoid_second_moments(a, e, n)
        wrong = 0.4 * np.prod(a) * a[2] ** 2 * xb(e, 0.5, 0.5) * xb(n, 2.0, 0.5)
        return sq.inertia_from_second_moments(i.at[2].set(wrong))

    return {
        "diameters for radii": (lambda a, e, n: sq.ellipsoid_volume(a / 2, e, n),
                                lambda a, e, n: sq.ellipsoid_inertia(a / 2, e, n)),
        "the toroid's B(n/2, n/2) in V": (lambda a, e, n: (2 / 3) * np.prod(a) * xb(e, 0.5, 0.5) * xb(n, 0.5, 0.5),
                                          sq.ellipsoid_inertia),
        "i3 with i1's B(2n, n/2)": (sq.ellipsoid_volume, moments_i3_slip),
    }


def _mutant_toroids():
    xb = sq.xbeta

    def no_parallel_axis(a, al, e, n):  # α² instead of 2α² in the radial factor of i1, i2
        a1, a2, a3 = a
        radial = al**2 * xb(n, 0.5, 0.5) + 3.0 * xb(n, 1.5, 0.5)
        v = a1 * a2 * a3 * al
        i = jnp.stack([v * a1**2 * xb(e, 1.5, 0.5) * radial, v * a2**2 * xb(e, 0.5, 1.5) * radial,
                       sq.toroid_second_moments(a, al, e, n)[2]])
        return sq.inertia_from_second_moments(i)

    return {
        "diameters for radii": (lambda a, al, e, n: sq.toroid_volume(a / 2, al, e, n),
                                lambda a, al, e, n: sq.toroid_inertia(a / 2, al, e, n)),
        "the ellipsoid's B(n, n/2) in V": (lambda a, al, e, n: 2 * np.prod(a) * al * xb(e, 0.5, 0.5) * xb(n, 1.0, 0.5),
                                           sq.toroid_inertia),
        "no parallel-axis term (α², not 2α²)": (sq.toroid_volume, no_parallel_axis),
    }


def test_table_check_rejects_plausible_slips(x64):
    """Negative control for the table tests: the same check, same radii, must reject known-wrong formulas.

    Each slip (radii read as diameters, a factor of the other family, a lost parallel-axis term) fails on
    every row of its table, the limit rows included, by far more than the 1e-12 the module meets.
    """
    for kind, table, mutants in (("E", ELLIPSOID_TABLE, _mutant_ellipsoids()), ("T", TOROID_TABLE, _mutant_toroids())):
        for label, (volume, inertia) in mutants.items():
            errors = {name: _row_error(kind, name, volume, inertia) for name in table}
            passed = [name for name, err in errors.items() if not err > 1e-3]
            assert not passed, f"the table check accepts the slip {label!r} on rows {passed}"


def test_sqfinal_golden_values(x64):
    """The numbers printed by the gem's C code (sqfinal.c, unit parameters, α = 1, density 1)."""
    one = np.ones(3)
    assert f"{float(sq.ellipsoid_volume(one, 1, 1)) / PI:.10f}" == "1.3333333333"
    assert f"{float(sq.toroid_volume(one, 1, 1, 1)) / PI**2:.10f}" == "2.0000000000"
    IE, IT = np.asarray(sq.ellipsoid_inertia(one, 1, 1)), np.asarray(sq.toroid_inertia(one, 1, 1, 1))
    assert [f"{x:.6f}" for x in np.diag(IE)] == ["1.675516"] * 3
    assert [f"{x:.6f}" for x in np.diag(IT)] == ["22.206610", "22.206610", "34.543615"]
    assert np.all(IE[~np.eye(3, dtype=bool)] == 0) and np.all(IT[~np.eye(3, dtype=bool)] == 0)
    g = sq.gamma_barr
    printed = {
        "gamma(1)": (g(1.0), "1.0000000000"),
        "gamma(1/2)^2": (g(0.5) ** 2, "3.1415926536"),
        "gamma(2)": (g(2.0), "1.0000000000"),
        "gamma(3)": (g(3.0), "2.0000000000"),
        "gamma(4)": (g(4.0), "6.0000000000"),
        "beta(1,1)": (g(1.0) ** 2 / g(2.0), "1.0000000000"),
        "beta(1,1/2)": (g(1.0) * g(0.5) / g(1.5), "2.0000000000"),
        "beta(1/2,1/2)": (g(0.5) ** 2 / g(1.0), "3.1415926536"),
    }
    for label, (val, text) in printed.items():
        assert f"{float(val):.10f}" == text, label


# --------------------------------------------------------------------------------------------------
# independent Cartesian quadrature (not Barr's shell coordinates)
# --------------------------------------------------------------------------------------------------


def _quad_ellipsoid(a, e, n, rel=1e-11):
    """(V, ∫x², ∫y², ∫z²) = 8 ∫₀^{a1} ∫₀^{y_max(x)} (h, x²h, y²h, h³/3) dy dx, h = z_max(x, y)."""
    a1, a2, a3 = a
    pe, en, hn = 2 / e, e / n, n / 2
    out = []
    for k in range(4):

        def inner(x, k=k):
            sx = (x / a1) ** pe
            ymax = a2 * max(0.0, 1 - sx) ** (e / 2)

            def f(y):
                h = a3 * max(0.0, 1 - (sx + (y / a2) ** pe) ** en) ** hn
                return (h, x * x * h, y * y * h, h**3 / 3)[k]

            return si.quad(f, 0.0, ymax, epsabs=0, epsrel=rel, limit=200)[0]

        out.append(8 * si.quad(inner, 0.0, a1, epsabs=0, epsrel=rel, limit=200)[0])
    return np.array(out)


def _quad_toroid(a, alpha, e, n, rel=1e-11):
    """The same over the annulus α − 1 <= r_xy <= α + 1, h = a3 (1 − |r_xy − α|^{2/n})^{n/2}.

    The integrand has a corner on the centre line r_xy = α and the y-limits change form at
    x = a1 (α − 1) and have a kink at x = a1 α: the integrals are split there.
    """
    a1, a2, a3 = a
    pe, pn = 2 / e, 2 / n

    def yb(x, rho):
        return a2 * max(0.0, rho**pe - (x / a1) ** pe) ** (e / 2)

    out = []
    for k in range(4):

        def inner(x, k=k):
            y0 = yb(x, alpha - 1) if x < a1 * (alpha - 1) else 0.0
            y1 = yb(x, alpha + 1)
            sx = (x / a1) ** pe

            def f(y):
                r = (sx + (y / a2) ** pe) ** (e / 2)
                h = a3 * max(0.0, 1 - abs(r - alpha) ** pn) ** (n / 2)
                return (h, x * x * h, y * y * h, h**3 / 3)[k]

            cuts = [y0, y1]
            if x < a1 * alpha and y0 < yb(x, alpha) < y1:
                cuts = [y0, yb(x, alpha), y1]
            return sum(si.quad(f, lo, hi, epsabs=0, epsrel=rel, limit=200)[0] for lo, hi in zip(cuts, cuts[1:]))

        xs = [0.0, a1 * (alpha - 1), a1 * alpha, a1 * (alpha + 1)]
        out.append(8 * sum(si.quad(inner, lo, hi, epsabs=0, epsrel=rel, limit=200)[0] for lo, hi in zip(xs, xs[1:])))
    return np.array(out)


@pytest.mark.parametrize("a, e, n", [((1.0, 2.0, 3.0), 0.6, 1.8), ((1.3, 0.7, 0.9), 2.5, 0.4)])
def test_ellipsoid_against_cartesian_quadrature(x64, a, e, n):
    want = _quad_ellipsoid(a, e, n)
    got = np.concatenate([[sq.ellipsoid_volume(a, e, n)], sq.ellipsoid_second_moments(a, e, n)])
    np.testing.assert_allclose(got, want, rtol=1e-11)


@pytest.mark.parametrize("a, alpha, e, n", [((1.0, 1.5, 0.8), 2.5, 0.7, 1.3), ((0.6, 0.9, 1.2), 1.6, 1.8, 0.5)])
def test_toroid_against_cartesian_quadrature(x64, a, alpha, e, n):
    want = _quad_toroid(a, alpha, e, n)
    got = np.concatenate([[sq.toroid_volume(a, alpha, e, n)], sq.toroid_second_moments(a, alpha, e, n)])
    np.testing.assert_allclose(got, want, rtol=1e-11)


# --------------------------------------------------------------------------------------------------
# Monte Carlo with standard errors (and a negative control)
# --------------------------------------------------------------------------------------------------

N_MC = 1_000_000
# 12 bodies × 7 estimates = 84 comparisons; |z| < 4.5 each gives a family-wise α < 84 · 6.8e-6 ≈ 6e-4
# (the rotated-body test adds 6 more, still below 1e-3).
Z_MC = 4.5


def _mc(key, inside, half):
    """MC estimates and standard errors of (V, ∫x², ∫y², ∫z², ∫xy, ∫xz, ∫yz) over the box [−half, half]."""
    half = jnp.asarray(half, jnp.float32)
    p = jax.random.uniform(key, (N_MC, 3), jnp.float32, -1.0, 1.0) * half
    w = (inside(p) < 0).astype(jnp.float32) * jnp.prod(2 * half)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    g = jnp.stack([w, w * x * x, w * y * y, w * z * z, w * x * y, w * x * z, w * y * z])
    return jnp.mean(g, axis=1), jnp.std(g, axis=1) / math.sqrt(N_MC)


def _mc_cases():
    rng = np.random.default_rng(20240808)
    ell = [(rng.uniform(0.5, 2.0, 3), *rng.uniform(0.3, 2.5, 2)) for _ in range(6)]
    tor = [(rng.uniform(0.5, 2.0, 3), rng.uniform(1.2, 3.0), *rng.uniform(0.3, 2.5, 2)) for _ in range(6)]
    return ell, tor


@jax.jit
def _ellipsoid_mc_jit(key, a, e, n):
    return _mc(key, lambda p: sq.ellipsoid_inside_outside(p, a, e, n), a)


@jax.jit
def _toroid_mc_jit(key, a, al, e, n):
    half = jnp.stack([a[0] * (al + 1), a[1] * (al + 1), a[2]])
    return _mc(key, lambda p: sq.toroid_inside_outside(p, a, al, e, n), half)


def _f32(*xs):
    return [jnp.asarray(x, jnp.float32) for x in xs]


def _ellipsoid_mc(k, a, e, n):
    return [np.asarray(r, np.float64) for r in _ellipsoid_mc_jit(jax.random.key(k), *_f32(a, e, n))]


def _toroid_mc(k, a, al, e, n):
    return [np.asarray(r, np.float64) for r in _toroid_mc_jit(jax.random.key(100 + k), *_f32(a, al, e, n))]


def test_monte_carlo_agrees_within_standard_errors(x64):
    ell, tor = _mc_cases()
    with jax.enable_x64(False):
        mc_e = [_ellipsoid_mc(k, *c) for k, c in enumerate(ell)]
        mc_t = [_toroid_mc(k, *c) for k, c in enumerate(tor)]
    for (a, e, n), (mean, se) in zip(ell, mc_e):
        want = np.concatenate([[sq.ellipsoid_volume(a, e, n)], sq.ellipsoid_second_moments(a, e, n), np.zeros(3)])
        z = (mean - want) / se
        assert np.all(np.abs(z) < Z_MC), (a, e, n, z)
    for (a, al, e, n), (mean, se) in zip(tor, mc_t):
        want = np.concatenate([[sq.toroid_volume(a, al, e, n)], sq.toroid_second_moments(a, al, e, n), np.zeros(3)])
        z = (mean - want) / se
        assert np.all(np.abs(z) < Z_MC), (a, al, e, n, z)
    # Negative controls, same samples and threshold: two plausible slips must be rejected everywhere.
    for (a, e, n), (mean, se) in zip(ell, mc_e):
        # the toroid's n-factor β(n/2, n/2) in the ellipsoid volume instead of β(n, n/2)
        wrong = sq.ellipsoid_volume(a, e, n) * sq.xbeta(n, 0.5, 0.5) / sq.xbeta(n, 1.0, 0.5)
        assert abs(mean[0] - wrong) / se[0] > Z_MC
    for (a, al, e, n), (mean, se) in zip(tor, mc_t):
        # the toroid's i1 without the 3β(3n/2, n/2) term (the tube's own spread)
        right = sq.toroid_second_moments(a, al, e, n)[0]
        rad = 2 * al**2 * sq.xbeta(n, 0.5, 0.5)
        wrong = right * rad / (rad + 3 * sq.xbeta(n, 1.5, 0.5))
        assert abs(mean[1] - wrong) / se[1] > Z_MC


def test_rotated_body_monte_carlo_matches_world_tensor(x64):
    """MC of the inertia tensor of a rotated superquadric agrees with R I Rᵀ (off-diagonals included)."""
    a, e, n = np.array([1.6, 1.0, 0.5]), 0.4, 1.3
    q = quat.normalize(jnp.array([0.8, 0.3, -0.5, 0.2]))
    R = np.asarray(quat.to_matrix(q))
    I_world = np.asarray(sq.inertia_world(sq.ellipsoid_inertia(a, e, n), R))
    with jax.enable_x64(False):
        Rf = jnp.asarray(R, jnp.float32)
        af = jnp.asarray(a, jnp.float32)
        # a world point p is inside iff its body coordinates Rᵀ p are inside the body
        inside = jax.jit(lambda p: sq.ellipsoid_inside_outside(p @ Rf, af, e, n))
        mean, se = (np.asarray(r, np.float64) for r in jax.jit(_mc, static_argnums=1)(jax.random.key(7), inside, np.full(3, np.linalg.norm(a))))
    i1, i2, i3, ixy, ixz, iyz = mean[1:]
    s1, s2, s3, sxy, sxz, syz = se[1:]
    I_mc = np.array([[i2 + i3, -ixy, -ixz], [-ixy, i1 + i3, -iyz], [-ixz, -iyz, i1 + i2]])
    tol = Z_MC * np.array([[s2 + s3, sxy, sxz], [sxy, s1 + s3, syz], [sxz, syz, s1 + s2]])
    assert np.all(np.abs(I_mc - I_world) < tol), (I_mc - I_world) / tol
    assert np.abs(I_world[0, 1]) > 10 * tol[0, 1]  # the off-diagonal terms are really there
    # the gem's printed contraction Σ_k Σ_j R_ik R_jj I_kj (repeated j) is rejected by the same test
    I_body = np.asarray(sq.ellipsoid_inertia(a, e, n))
    printed = np.einsum("ik,jj,kj->ij", R, R, I_body)
    assert np.any(np.abs(I_mc - printed) > tol)


# --------------------------------------------------------------------------------------------------
# known physics and structure
# --------------------------------------------------------------------------------------------------


def test_textbook_bodies(x64):
    r, a3, al = 1.7, 0.6, 2.3
    # sphere: I = (2/5) M r²
    M = sq.ellipsoid_volume([r, r, r], 1, 1)
    np.testing.assert_allclose(sq.ellipsoid_inertia([r, r, r], 1, 1), 0.4 * M * r**2 * np.eye(3), rtol=1e-13)
    # box with half-widths a: I11 = M (a2² + a3²) / 3
    a = np.array([0.4, 1.1, 2.0])
    M = sq.ellipsoid_volume(a, 0, 0)
    want = M / 3 * np.array([a[1] ** 2 + a[2] ** 2, a[0] ** 2 + a[2] ** 2, a[0] ** 2 + a[1] ** 2])
    np.testing.assert_allclose(_diag(sq.ellipsoid_inertia(a, 0, 0)), want, rtol=1e-13)
    # circular cylinder, radius r, height 2 a3: I33 = M r²/2, I11 = M (3 r² + (2 a3)²) / 12
    M = sq.ellipsoid_volume([r, r, a3], 1, 0)
    np.testing.assert_allclose(M, PI * r**2 * 2 * a3, rtol=1e-13)
    np.testing.assert_allclose(
        _diag(sq.ellipsoid_inertia([r, r, a3], 1, 0)),
        [M * (3 * r**2 + 4 * a3**2) / 12, M * (3 * r**2 + 4 * a3**2) / 12, M * r**2 / 2],
        rtol=1e-13,
    )
    # round torus, tube radius r, centre-line radius R = α r: I33 = M (R² + 3r²/4), I11 = M (R²/2 + 5r²/8)
    R = al * r
    M = sq.toroid_volume([r, r, r], al, 1, 1)
    np.testing.assert_allclose(M, 2 * PI**2 * R * r**2, rtol=1e-13)
    np.testing.assert_allclose(
        _diag(sq.toroid_inertia([r, r, r], al, 1, 1)),
        [M * (R**2 / 2 + 5 * r**2 / 8)] * 2 + [M * (R**2 + 3 * r**2 / 4)],
        rtol=1e-13,
    )
    # regular octahedron |x| + |y| + |z| <= 1 (e = n = 2): ∫x² dV = 2/15
    np.testing.assert_allclose(sq.ellipsoid_second_moments(np.ones(3), 2, 2), [2 / 15] * 3, rtol=1e-13)


def test_density_scales_the_tensor(x64):
    a = np.array([0.9, 1.4, 0.6])
    np.testing.assert_allclose(
        sq.ellipsoid_inertia(a, 0.7, 1.2, density=7.8), 7.8 * sq.ellipsoid_inertia(a, 0.7, 1.2), rtol=1e-14
    )
    np.testing.assert_allclose(
        sq.toroid_inertia(a, 2.0, 0.7, 1.2, density=jnp.array([1.0, 2.5]))[1],
        2.5 * sq.toroid_inertia(a, 2.0, 0.7, 1.2),
        rtol=1e-14,
    )


def test_structure_symmetry_and_triangle_inequality(x64):
    rng = np.random.default_rng(3)
    a = rng.uniform(0.3, 3, (200, 3))
    e, n, al = rng.uniform(0, 4, 200), rng.uniform(0, 4, 200), rng.uniform(1, 4, 200)
    for I, Isw, i in [
        (sq.ellipsoid_inertia(a, e, n), sq.ellipsoid_inertia(a[:, [1, 0, 2]], e, n), sq.ellipsoid_second_moments(a, e, n)),
        (sq.toroid_inertia(a, al, e, n), sq.toroid_inertia(a[:, [1, 0, 2]], al, e, n), sq.toroid_second_moments(a, al, e, n)),
    ]:
        d, dsw = _diag(I), _diag(Isw)
        np.testing.assert_allclose(dsw[[1, 0, 2]], d, rtol=1e-13)  # swapping a1 ↔ a2 swaps I11 ↔ I22
        np.testing.assert_allclose(i[:, 0] / i[:, 1], a[:, 0] ** 2 / a[:, 1] ** 2, rtol=1e-12)
        assert np.all(d[0] + d[1] >= d[2] * (1 - 1e-14))
        assert np.all(d[0] + d[2] >= d[1] * (1 - 1e-14)) and np.all(d[1] + d[2] >= d[0] * (1 - 1e-14))
        assert np.all(np.asarray(I)[:, ~np.eye(3, dtype=bool)] == 0)


def test_toroid_volume_is_linear_in_alpha_and_monotone_in_exponents(x64):
    a = np.array([1.0, 0.8, 0.5])
    v = np.array([sq.toroid_volume(a, al, 0.7, 1.1) for al in (1.0, 2.0, 3.0)])
    np.testing.assert_allclose(v / v[0], [1, 2, 3], rtol=1e-13)
    # rounder exponents carve more away: the volume decreases as e or n grows
    es = np.linspace(0, 3, 31)
    assert np.all(np.diff(np.asarray(sq.ellipsoid_volume(a, es, 1.0))) < 0)
    assert np.all(np.diff(np.asarray(sq.ellipsoid_volume(a, 1.0, es))) < 0)


# --------------------------------------------------------------------------------------------------
# derivatives
# --------------------------------------------------------------------------------------------------


def test_homogeneity_via_grad(x64):
    """Euler's theorem: V is homogeneous of degree 3 in a, the i's of degree 5, V_T of degree 1 in α."""
    a, e, n, al = jnp.array([0.7, 1.9, 1.2]), 0.8, 1.6, 2.2
    dV = jax.grad(sq.ellipsoid_volume)(a, e, n)
    np.testing.assert_allclose(jnp.dot(a, dV), 3 * sq.ellipsoid_volume(a, e, n), rtol=1e-13)
    J = jax.jacfwd(sq.ellipsoid_second_moments)(a, e, n)
    np.testing.assert_allclose(J @ a, 5 * sq.ellipsoid_second_moments(a, e, n), rtol=1e-13)
    J = jax.jacfwd(sq.toroid_second_moments)(a, al, e, n)
    np.testing.assert_allclose(J @ a, 5 * sq.toroid_second_moments(a, al, e, n), rtol=1e-13)
    np.testing.assert_allclose(jax.grad(sq.toroid_volume, 1)(a, al, e, n), sq.toroid_volume(a, al, e, n) / al, rtol=1e-13)


def test_gradients_against_digamma_formulas(x64):
    a = jnp.array([1.1, 0.6, 1.5])
    for e, n in [(0.3, 0.7), (1.0, 1.0), (2.2, 3.1)]:
        dlv = jax.grad(lambda e_, n_: jnp.log(sq.ellipsoid_volume(a, e_, n_)), (0, 1))(e, n)
        psi = ss.digamma
        np.testing.assert_allclose(dlv[0], 1 / e + psi(e / 2) - psi(e), rtol=1e-12)
        np.testing.assert_allclose(dlv[1], 1 / n + psi(n) + psi(n / 2) / 2 - 1.5 * psi(1.5 * n), rtol=1e-12)
        dli1 = jax.grad(lambda e_: jnp.log(sq.ellipsoid_second_moments(a, e_, n)[0]))(e)
        np.testing.assert_allclose(dli1, 1 / e + 1.5 * psi(1.5 * e) + psi(e / 2) / 2 - 2 * psi(2 * e), rtol=1e-12)


def test_gradient_at_the_limits_is_the_one_sided_derivative(x64):
    a = jnp.array([1.0, 2.0, 0.5])
    for f in (
        lambda e, n: sq.ellipsoid_volume(a, e, n),
        lambda e, n: sq.ellipsoid_second_moments(a, e, n).sum(),
        lambda e, n: sq.toroid_second_moments(a, 1.7, e, n).sum(),
    ):
        g = jax.grad(f, (0, 1))(0.0, 0.0)
        assert np.all(np.isfinite(g))
        h = 1e-6
        np.testing.assert_allclose(g[0], (f(h, 0.0) - f(0.0, 0.0)) / h, atol=1e-5 * abs(f(0.0, 0.0)))
        np.testing.assert_allclose(g[1], (f(0.0, h) - f(0.0, 0.0)) / h, atol=1e-5 * abs(f(0.0, 0.0)))
    # the block's volume is stationary in e at e = 0 (4 Γ(1 + e/2)² / Γ(1 + e) has zero slope there)
    assert float(jax.grad(sq.ellipsoid_volume, 1)(a, 0.0, 1.0)) == 0.0


def _mass_properties(x):
    """Every mass property of both families as one vector, of x = (a1, a2, a3, α, e, n, ρ)."""
    a, al, e, n, rho = x[:3], x[3], x[4], x[5], x[6]
    return jnp.concatenate([
        sq.ellipsoid_inertia(a, e, n, rho).ravel(),
        sq.toroid_inertia(a, al, e, n, rho).ravel(),
        jnp.stack([sq.ellipsoid_volume(a, e, n), sq.toroid_volume(a, al, e, n)]),
    ])


# one compilation each: the values at a batch of points, and both Jacobians (fwd and rev) at a batch of points
_mass_properties_at = jax.jit(jax.vmap(_mass_properties))
_mass_jacobians_at = jax.jit(jax.vmap(lambda x: (jax.jacfwd(_mass_properties)(x), jax.jacrev(_mass_properties)(x))))


def _volumes_en(en):  # V_E + V_T as a function of (e, n), at fixed a = (0.9, 1.3, 0.7), α = 1.8
    a = jnp.array([0.9, 1.3, 0.7])
    return sq.ellipsoid_volume(a, en[0], en[1]) + sq.toroid_volume(a, 1.8, en[0], en[1])


_volumes_grad_at = jax.jit(jax.vmap(jax.grad(_volumes_en)))
# second derivatives both ways: forward over reverse (jax.hessian) and reverse over reverse
_volumes_hessians_at = jax.jit(jax.vmap(lambda en: (jax.hessian(_volumes_en)(en), jax.jacrev(jax.grad(_volumes_en))(en))))


def test_check_grads_every_parameter(x64):
    """First derivatives (fwd and rev) in a, α, e, n, ρ, at a generic point and at the limits e, n = 0.

    The full Jacobians (forward and reverse mode, which must agree to rounding) are compared, column by
    column, with finite differences in every one of the seven parameters: that checks every direction that
    ``check_grads`` samples one of. At the interior point all differences are central. At the limits the closed
    forms are defined on one side only (under jit an exponent below 0 gives NaN), so there the derivatives in
    e and n are compared with one-sided second-order differences, those in a, α and ρ (interior directions)
    with central ones. Second derivatives in the exponents, where the β-products are most curved: the full
    Hessians (forward over reverse and reverse over reverse) against differences of the gradient, central at
    the generic point and one-sided at the block e = n = 0. All the finite-difference points are evaluated in
    one batched, jitted call.
    """
    a, al, rho = np.array([0.9, 1.3, 0.7]), 1.8, 2.0
    h = 1e-5
    points = [(0.7, 1.3), (0.0, 0.0), (0.0, 1.2), (2.5, 0.0)]  # (e, n): generic, then the limits
    X = np.array([[*a, al, e, n, rho] for e, n in points])
    steps = h * np.eye(7)
    # stencil per point and parameter k: x, x + h e_k, x − h e_k, x + 2h e_k
    stencil = np.concatenate([X[:, None, None, :] + c * steps[None, None, :, :] for c in (1, -1, 2)], 1)
    values = np.asarray(_mass_properties_at(jnp.asarray(np.concatenate([X, stencil.reshape(-1, 7)]))))
    f0, fs = values[: len(X)], values[len(X):].reshape(len(X), 3, 7, -1)
    J_fwd, J_rev = (np.asarray(J) for J in _mass_jacobians_at(jnp.asarray(X)))
    for p, (e, n) in enumerate(points):
        assert np.all(np.isfinite(J_fwd[p]))
        np.testing.assert_allclose(J_fwd[p], J_rev[p], rtol=1e-12, atol=1e-12)
        for k in range(7):
            plus, minus, plus2 = fs[p, 0, k], fs[p, 1, k], fs[p, 2, k]
            if (k == 4 and e == 0) or (k == 5 and n == 0):  # one-sided, O(h²)
                fd = (-3 * f0[p] + 4 * plus - plus2) / (2 * h)
            else:
                fd = (plus - minus) / (2 * h)
            # the derivatives in e at e = 0 are exactly 0, so the tolerance is scaled by the outputs' size
            scale = float(np.max(np.abs(f0[p]))) / max(abs(float(X[p, k])), 1.0)
            np.testing.assert_allclose(J_fwd[p][:, k], fd, rtol=1e-6, atol=1e-7 * scale, err_msg=f"k={k}, e={e}, n={n}")
    # second derivatives in the exponents: the gradient at (e, n) + c h2 e_j, c = 0, 1, -1, 2
    h2 = 1e-4
    base = np.array([[0.7, 1.3], [0.0, 0.0]])
    offsets = np.array([0.0, 1.0, -1.0, 2.0])[:, None, None] * h2 * np.eye(2)[None]  # (c, j, 2)
    P = base[:, None, None, :] + offsets[None]  # (point, c, j, 2)
    G = np.asarray(_volumes_grad_at(jnp.asarray(P.reshape(-1, 2)))).reshape(P.shape)  # (point, c, j, i)
    H_fwd_rev, H_rev_rev = (np.asarray(H) for H in _volumes_hessians_at(jnp.asarray(base)))
    np.testing.assert_allclose(H_fwd_rev, H_rev_rev, rtol=1e-12, atol=1e-12)
    for p in range(2):
        for j in range(2):
            if p == 0:  # generic point: central differences
                fd = (G[p, 1, j] - G[p, 2, j]) / (2 * h2)
            else:  # the block: one-sided, O(h²)
                fd = (-3 * G[p, 0, j] + 4 * G[p, 1, j] - G[p, 3, j]) / (2 * h2)
            np.testing.assert_allclose(H_fwd_rev[p][:, j], fd, rtol=1e-5, atol=1e-6, err_msg=f"point {p}, j={j}")


# --------------------------------------------------------------------------------------------------
# geometry: surfaces, inside–outside functions, normals
# --------------------------------------------------------------------------------------------------

GEOMETRY = [((1.0, 2.0, 3.0), 0.6, 1.8), ((0.5, 1.2, 0.8), 1.0, 1.0), ((1.4, 0.9, 1.1), 2.6, 0.3), ((1, 1, 1), 0.1, 3.0)]


@pytest.mark.parametrize("a, e, n", GEOMETRY)
def test_ellipsoid_surface_is_the_zero_set(x64, a, e, n):
    rng = np.random.default_rng(1)
    u, v = rng.uniform(-PI, PI, 500), rng.uniform(-PI / 2, PI / 2, 500)
    p = sq.ellipsoid_surface(u, v, a, e, n)
    np.testing.assert_allclose(sq.ellipsoid_inside_outside(p, a, e, n), 0, atol=1e-12)
    np.testing.assert_allclose(sq.ellipsoid_gauge(p, a, e, n), 1, atol=1e-13)
    for r in (0.3, 0.9, 1.7):  # F = f + 1 is homogeneous of degree 2/n
        np.testing.assert_allclose(sq.ellipsoid_inside_outside(r * p, a, e, n), r ** (2 / n) - 1, rtol=1e-11, atol=1e-12)
    # the radius along each direction reproduces the surface point
    np.testing.assert_allclose(sq.ellipsoid_radius(p, a, e, n), np.linalg.norm(p, axis=-1), rtol=1e-12)


@pytest.mark.parametrize("a, e, n", GEOMETRY)
def test_toroid_surface_is_the_zero_set(x64, a, e, n):
    rng = np.random.default_rng(2)
    u, v = rng.uniform(-PI, PI, 500), rng.uniform(-PI, PI, 500)
    for al in (1.3, 2.0, 3.5):
        p = sq.toroid_surface(u, v, a, al, e, n)
        np.testing.assert_allclose(sq.toroid_inside_outside(p, a, al, e, n), 0, atol=1e-11)
        # the centre line r_xy = α (z = 0) is inside, the axis is outside
        centre = sq.toroid_surface(u, 0 * u + PI / 2, a, al, e, n) * np.array([1, 1, 0])  # z = 0, r_xy = α
        assert np.all(sq.toroid_inside_outside(centre, a, al, e, n) < 0)
        assert np.all(sq.toroid_inside_outside(np.array([[0.0, 0.0, 0.0]]), a, al, e, n) > 0)


def _cos(x, y):
    x, y = np.asarray(x), np.asarray(y)
    return np.sum(x * y, -1) / np.linalg.norm(x, axis=-1) / np.linalg.norm(y, axis=-1)


@pytest.mark.parametrize("a, e, n", GEOMETRY[:3])
def test_normals_parametric_tangent_cross_and_gradient_agree(x64, a, e, n):
    """N(u, v) ∥ ∂x/∂u × ∂x/∂v ∥ ∇f, all three with the same (outward) orientation, for both families."""
    rng = np.random.default_rng(4)
    u, v = rng.uniform(-PI, PI, 200), rng.uniform(-1.4, 1.4, 200)
    for family, v_s, surf, grad in [
        ("ellipsoid", v, lambda u, v: sq.ellipsoid_surface(u, v, a, e, n), lambda p: sq.ellipsoid_implicit_normal(p, a, e, n)),
        ("toroid", 2.2 * v, lambda u, v: sq.toroid_surface(u, v, a, 2.2, e, n), lambda p: sq.toroid_implicit_normal(p, a, 2.2, e, n)),
    ]:
        xu = jax.vmap(jax.jacfwd(surf, 0))(u, v_s)
        xv = jax.vmap(jax.jacfwd(surf, 1))(u, v_s)
        cross = np.cross(xu, xv)
        N = sq.parametric_normal(u, v_s, a, e, n)
        G = grad(surf(u, v_s))
        np.testing.assert_allclose(_cos(N, cross), 1, atol=1e-9, err_msg=family)
        np.testing.assert_allclose(_cos(N, G), 1, atol=1e-9, err_msg=family)
        # outward: a small step along N leaves the body, against N enters it (the step is tiny because
        # for e > 2 the body has cusps only ~1e-8 thick next to some sampled points)
        p = np.asarray(surf(u, v_s))
        Nu = np.asarray(sq.parametric_normal(u, v_s, a, e, n, unit=True))
        np.testing.assert_allclose(np.linalg.norm(Nu, axis=-1), 1, rtol=1e-14)
        f = (lambda q: sq.ellipsoid_inside_outside(q, a, e, n)) if family == "ellipsoid" else (
            lambda q: sq.toroid_inside_outside(q, a, 2.2, e, n))
        assert np.all(np.asarray(f(p + 1e-9 * Nu)) > 0) and np.all(np.asarray(f(p - 1e-9 * Nu)) < 0)


def test_toroid_ring_function_is_positive(x64):
    v = np.linspace(-PI, PI, 1001)
    for n in (0.2, 1.0, 3.0):
        for al in (1.0001, 1.5, 3.0):
            p = sq.toroid_surface(0.0, v, [1, 1, 1], al, 1.0, n)  # at u = 0, x = c_T(v, n, α)
            assert np.all(np.asarray(p[:, 0]) > 0)


def test_inside_outside_float32_is_stable_for_tiny_exponents():
    """|x|^{2/e} overflows float32 for e < 0.1 if evaluated naively; the scaled evaluation does not."""
    a = jnp.ones(3, jnp.float32)
    p = jnp.array([[0.5, 0.6, 0.2], [1.1, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 2.0, 1.0]], jnp.float32)
    for e, n in [(0.01, 0.01), (0.02, 1.0), (1.0, 0.005), (0.0, 0.0)]:
        f = np.asarray(sq.ellipsoid_inside_outside(p, a, e, n))
        assert f.dtype == np.float32
        assert f[0] < 0 and f[1] > 0 and f[2] == -1 and f[3] > 0
        assert not np.any(np.isnan(f))
    # the naive formula overflows to inf − inf = NaN (or 0·inf) where the scaled one is fine
    x = jnp.float32(3.0)
    naive = (x ** (2 / 0.01) + x ** (2 / 0.01)) ** (0.01 / 0.01)
    assert not np.isfinite(float(naive))
    g = np.asarray(sq.ellipsoid_gauge(jnp.array([3.0, 3.0, 1.0], jnp.float32), a, 0.01, 0.01))
    np.testing.assert_allclose(g, 3.0 * 2 ** 0.005, rtol=1e-6)  # (3^200 + 3^200)^(1/200), exactly


def test_inside_outside_limits_at_zero_exponent(x64):
    a = np.array([1.0, 2.0, 0.5])
    rng = np.random.default_rng(5)
    p = rng.uniform(-1.5, 1.5, (2000, 3)) * a
    box = np.all(np.abs(p) < a, axis=-1)
    np.testing.assert_array_equal(np.asarray(sq.ellipsoid_inside_outside(p, a, 0.0, 0.0)) < 0, box)
    cyl = (np.sum((p[:, :2] / a[:2]) ** 2, -1) < 1) & (np.abs(p[:, 2]) < a[2])
    np.testing.assert_array_equal(np.asarray(sq.ellipsoid_inside_outside(p, a, 1.0, 0.0)) < 0, cyl)


def test_implicit_normal_broadcasts_and_is_jittable(x64):
    a = jnp.array([1.0, 2.0, 3.0])
    p = sq.ellipsoid_surface(jnp.linspace(-3, 3, 7), 0.3, a, 0.6, 1.8)
    g1 = sq.ellipsoid_implicit_normal(p, a, 0.6, 1.8)
    g2 = jax.jit(sq.ellipsoid_implicit_normal)(p, a, 0.6, 1.8)
    g3 = jnp.stack([sq.ellipsoid_implicit_normal(q, a, 0.6, 1.8) for q in p])
    assert g1.shape == (7, 3)
    np.testing.assert_allclose(g1, g2, rtol=1e-13)
    np.testing.assert_allclose(g1, g3, rtol=1e-13)


# --------------------------------------------------------------------------------------------------
# meshes
# --------------------------------------------------------------------------------------------------


def _mesh_moments(points, faces):
    """Divergence theorem over tetrahedra (origin, a, b, c): V and ∫x², ∫y², ∫z²."""
    P, faces = np.asarray(points, np.float64), np.asarray(faces)
    A, B, C = P[faces[:, 0]], P[faces[:, 1]], P[faces[:, 2]]
    det = np.einsum("ij,ij->i", A, np.cross(B, C))
    sq_ = A**2 + B**2 + C**2 + A * B + B * C + C * A
    return np.concatenate([[det.sum() / 6], (det[:, None] * sq_).sum(0) / 60])


@pytest.mark.parametrize("kind", ["ellipsoid", "toroid"])
def test_mesh_is_a_closed_oriented_manifold(x64, kind):
    nu, nv = 24, 12
    if kind == "ellipsoid":
        P, F = sq.ellipsoid_mesh([1.0, 2.0, 0.5], 0.4, 1.5, (nu, nv))
        chi = 2
    else:
        P, F = sq.toroid_mesh([1.0, 2.0, 0.5], 1.5, 0.4, 1.5, (nu, nv))
        chi = 0
    edges = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    directed = {tuple(e) for e in edges}
    assert len(directed) == len(edges)  # each directed edge once ...
    assert all((b, a) in directed for a, b in directed)  # ... and its reverse once: closed and oriented
    assert P.shape[0] - len(edges) // 2 + F.shape[0] == chi  # Euler characteristic
    assert _mesh_moments(P, F)[0] > 0  # outward orientation: positive signed volume


def test_mesh_moments_converge_to_the_closed_form_at_second_order(x64):
    emesh, tmesh = jax.jit(sq.ellipsoid_mesh, static_argnums=3), jax.jit(sq.toroid_mesh, static_argnums=4)
    for make, exact in [
        (lambda r: emesh(jnp.array([1.0, 0.7, 1.3]), 1.0, 1.0, r),
         np.concatenate([[sq.ellipsoid_volume([1.0, 0.7, 1.3], 1, 1)], sq.ellipsoid_second_moments([1.0, 0.7, 1.3], 1, 1)])),
        (lambda r: tmesh(jnp.array([0.5, 0.5, 0.5]), 2.0, 1.0, 1.0, r),
         np.concatenate([[sq.toroid_volume([0.5] * 3, 2.0, 1, 1)], sq.toroid_second_moments([0.5] * 3, 2.0, 1, 1)])),
    ]:
        errs = [np.abs(_mesh_moments(*make((16 * k, 8 * k))) / exact - 1) for k in (1, 2, 4)]
        ratios = np.array(errs[:-1]) / np.array(errs[1:])
        assert np.all((ratios > 3.5) & (ratios < 4.5)), ratios
        assert np.all(errs[-1] < 1.5e-2)  # at 64 × 32


def test_mesh_batches_over_parameters(x64):
    a = jnp.array([[1.0, 1.0, 1.0], [2.0, 1.0, 0.5]])
    P, F = sq.ellipsoid_mesh(a, jnp.array([1.0, 0.3]), 1.0, (8, 4))
    assert P.shape == (2, 2 + 3 * 8, 3)
    P1, F1 = sq.ellipsoid_mesh(a[1], 0.3, 1.0, (8, 4))
    np.testing.assert_array_equal(F, F1)
    np.testing.assert_allclose(P[1], P1, rtol=1e-15)
    Pt, _ = sq.toroid_mesh(a, 2.0, 1.0, jnp.array([0.5, 1.0]), (8, 4))
    assert Pt.shape == (2, 32, 3)
    with pytest.raises(ValueError, match="resolution"):
        sq.ellipsoid_mesh(a, 1.0, 1.0, (2, 4))


# --------------------------------------------------------------------------------------------------
# the gem's own numerics: Appendix C's Γ and Appendix B's printed matrix
# --------------------------------------------------------------------------------------------------


def test_gamma_continued_fraction(x64):
    x = np.concatenate([np.linspace(0.01, 10, 4000), [0.5, 1, 2, 3, 4, 5]])
    rel = np.abs(np.asarray(sq.gamma_barr(x)) / ss.gamma(x) - 1)
    assert rel.max() < 1e-13
    # the +5 shift matters: the bare continued fraction is only good to ~1e-3 at x = 1/2
    y = 0.5
    t = sq._GAMMA_CF[6] / y
    for g in reversed(sq._GAMMA_CF[:6]):
        t = g / (y + t)
    bare = math.exp(0.5 * math.log(2 * PI) - y + (y - 0.5) * math.log(y) + t)
    assert 1e-4 < abs(bare / math.sqrt(PI) - 1) < 1e-3
    with pytest.raises(ValueError, match="x > 0"):
        sq.gamma_barr(-0.5)


def test_printed_appendix_b_matrix_is_not_a_rotation_and_the_corrected_one_is(x64):
    rng = np.random.default_rng(6)
    q = quat.normalize(jnp.asarray(rng.normal(size=(1000, 4))))
    Rp = np.asarray(sq.rotation_matrix_as_printed(q))
    Rc = np.asarray(quat.to_matrix(q))
    eye = np.eye(3)
    orth_p = np.abs(np.swapaxes(Rp, -1, -2) @ Rp - eye).max(axis=(-1, -2))
    orth_c = np.abs(np.swapaxes(Rc, -1, -2) @ Rc - eye).max(axis=(-1, -2))
    assert np.all(orth_c < 1e-14) and np.allclose(np.linalg.det(Rc), 1)
    assert np.median(orth_p) > 0.1
    # the two matrices differ in exactly the two entries of the erratum
    diff = np.abs(Rp - Rc).max(axis=0)
    assert diff[0, 2] > 0.5 and diff[2, 0] > 0.5
    mask = np.ones((3, 3), bool)
    mask[0, 2] = mask[2, 0] = False
    assert diff[mask].max() < 1e-14
    q0, q1, q2, q3 = np.moveaxis(np.asarray(q), -1, 0)
    fixed = Rp.copy()
    fixed[:, 0, 2] += 2 * q0 * q2 - 2 * q2 * q3
    fixed[:, 2, 0] += -2 * q0 * q2 + 2 * q0 * q1
    np.testing.assert_allclose(fixed, Rc, atol=1e-14)


def test_world_tensor_invariants_and_the_printed_index_typo(x64):
    rng = np.random.default_rng(9)
    I = sq.toroid_inertia([0.7, 1.2, 0.4], 2.0, 0.5, 1.5)
    q = quat.normalize(jnp.asarray(rng.normal(size=(50, 4))))
    R = quat.to_matrix(q)
    Iw = np.asarray(sq.inertia_world(I, R))
    np.testing.assert_allclose(Iw, np.swapaxes(Iw, -1, -2), atol=1e-13)
    np.testing.assert_allclose(np.linalg.eigvalsh(Iw), np.broadcast_to(np.sort(np.diag(I)), (50, 3)), rtol=1e-12)
    np.testing.assert_allclose(np.trace(Iw, axis1=-2, axis2=-1), np.trace(I), rtol=1e-13)
    np.testing.assert_allclose(np.einsum("...ik,...jl,kl->...ij", R, R, I), Iw, rtol=1e-12, atol=1e-13)
    printed = np.einsum("nik,njj,kj->nij", R, R, I)  # Σ_k Σ_j R_ik R_jj I_kj, as printed
    assert np.abs(printed - Iw).max() > 1


# --------------------------------------------------------------------------------------------------
# dtypes, jit, vmap, bad inputs
# --------------------------------------------------------------------------------------------------


def test_float32_and_float64(dtype):
    a = jnp.array([0.8, 1.3, 0.6], dtype)
    for f, args in [
        (sq.ellipsoid_volume, (a, 0.7, 1.4)),
        (sq.toroid_volume, (a, 2.0, 0.7, 1.4)),
        (sq.ellipsoid_inertia, (a, 0.7, 1.4)),
        (sq.toroid_inertia, (a, 2.0, 0.7, 1.4)),
        (sq.ellipsoid_surface, (0.3, 0.2, a, 0.7, 1.4)),
        (sq.toroid_surface, (0.3, 0.2, a, 2.0, 0.7, 1.4)),
        (sq.ellipsoid_inside_outside, (jnp.array([0.1, 0.2, 0.3], dtype), a, 0.7, 1.4)),
        (sq.toroid_inside_outside, (jnp.array([1.1, 0.2, 0.3], dtype), a, 2.0, 0.7, 1.4)),
    ]:
        out = f(*args)
        assert out.dtype == dtype, f.__name__
        with jax.enable_x64(True):
            ref = f(*[jnp.asarray(x, jnp.float64) for x in args])
        np.testing.assert_allclose(np.asarray(out, np.float64), np.asarray(ref), rtol=2e-5, atol=1e-6, err_msg=f.__name__)


def test_jit_vmap_and_broadcasting(x64):
    rng = np.random.default_rng(10)
    a = jnp.asarray(rng.uniform(0.5, 2, (4, 5, 3)))
    e, n, al = jnp.asarray(rng.uniform(0, 3, (5,))), jnp.asarray(rng.uniform(0, 3, (4, 1))), 1.5
    I = sq.toroid_inertia(a, al, e, n)
    assert I.shape == (4, 5, 3, 3)
    Ij = jax.jit(sq.toroid_inertia)(a, al, e, n)
    Iv = jax.vmap(jax.vmap(sq.toroid_inertia, (0, None, 0, None)), (0, None, None, 0))(a, al, e, n[:, 0])
    np.testing.assert_allclose(Ij, I, rtol=1e-14)
    np.testing.assert_allclose(Iv, I, rtol=1e-14)
    assert sq.ellipsoid_volume(a, e, n).shape == (4, 5)
    assert sq.ellipsoid_surface(jnp.zeros((7, 1, 1)), 0.0, a, e, n).shape == (7, 4, 5, 3)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: sq.ellipsoid_volume([1, 1], 1, 1), r"shape \(\.\.\., 3\)"),
        (lambda: sq.ellipsoid_volume([1, -1, 1], 1, 1), "a .*> 0"),
        (lambda: sq.ellipsoid_volume([1, 0, 1], 1, 1), "a .*> 0"),
        (lambda: sq.ellipsoid_volume([1, 1, 1], -0.1, 1), "e .*>= 0"),
        (lambda: sq.ellipsoid_inertia([1, 1, 1], 1, -2), "n .*>= 0"),
        (lambda: sq.ellipsoid_inertia([1, 1, 1], 1, 1, density=0.0), "density"),
        (lambda: sq.toroid_volume([1, 1, 1], 0.9, 1, 1), "alpha .*>= 1"),
        (lambda: sq.toroid_inertia([1, 1, 1], 2.0, 1, -1), "n .*>= 0"),
        (lambda: sq.toroid_surface(0.0, 0.0, [1, 1, 1], 1.0, 1, 1), "alpha .*> 1"),
        (lambda: sq.toroid_inside_outside([2.0, 0, 0], [1, 1, 1], 1.0, 1, 1), "alpha .*> 1"),
        (lambda: sq.ellipsoid_surface(0.0, 0.0, [1, 1, 1], 0.0, 1), "e .*> 0"),
        (lambda: sq.parametric_normal(0.0, 0.0, [1, 1, 1], 1.0, 0.0), "n .*> 0"),
        (lambda: sq.ellipsoid_inside_outside([1, 1], [1, 1, 1], 1, 1), r"p must have shape"),
        (lambda: sq.ellipsoid_inside_outside([1, 1, 1], [1, 1, 1], -1, 1), "e .*>= 0"),
        (lambda: sq.inertia_from_second_moments([1, 2]), r"shape \(\.\.\., 3\)"),
        (lambda: sq.rotation_matrix_as_printed([1, 0, 0]), r"shape \(\.\.\., 4\)"),
        (lambda: sq.ellipsoid_volume([1.0, 2.0, 3.0j], 1, 1), "real"),
    ],
)
def test_bad_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_alpha_one_is_allowed_for_moments_only(x64):
    # α = 1 (horn toroid) is the exact limit used by sqfinal.c; the moments accept it
    assert np.isfinite(float(sq.toroid_volume([1, 1, 1], 1.0, 1, 1)))
    with pytest.raises(ValueError):
        sq.toroid_mesh([1, 1, 1], 1.0, 1, 1)


def test_under_jit_bad_values_do_not_raise_and_nan_propagates(x64):
    v = jax.jit(sq.ellipsoid_volume)(jnp.array([1.0, 1.0, 1.0]), -5.0, 1.0)  # unchecked: documented garbage/NaN
    assert v.shape == ()
    assert np.isnan(float(sq.ellipsoid_volume([1.0, np.nan, 1.0], 1, 1)))
    assert np.isnan(float(sq.toroid_volume([1.0, 1.0, 1.0], 2.0, np.nan, 1)))
    assert np.all(np.isnan(np.asarray(sq.ellipsoid_inertia([1.0, 1.0, 1.0], 1, np.nan)).diagonal()))


def test_xbeta_against_scipy_beta(x64):
    x = np.array([1e-6, 1e-3, 0.1, 0.7, 1.0, 2.5, 6.0])
    for p, q in [(0.5, 0.5), (1.0, 0.5), (1.5, 0.5), (2.0, 0.5), (1.0, 1.5), (0.5, 1.5)]:
        np.testing.assert_allclose(sq.xbeta(x, p, q), x * ss.beta(p * x, q * x), rtol=1e-12)
        assert float(sq.xbeta(0.0, p, q)) == pytest.approx((p + q) / (p * q), rel=1e-15)


def test_ellipsoid_radius_is_scale_invariant_in_the_direction():
    a = jnp.array([1.0, 0.8, 0.6], jnp.float32)
    d = jnp.array([[1.0, 2.0, -0.5], [0.0, 0.0, 3.0], [-1.0, 0.0, 0.0]], jnp.float32)
    r1, r2 = sq.ellipsoid_radius(d, a, 0.7, 1.2), sq.ellipsoid_radius(7.5 * d, a, 0.7, 1.2)
    assert r1.dtype == jnp.float32
    np.testing.assert_allclose(r1, r2, rtol=1e-6)
    np.testing.assert_allclose(r1[1:], [0.6, 1.0], rtol=1e-6)  # along the axes the radius is a_i


def test_under_jit_invalid_shape_parameters_give_nan(x64):
    """Under jit the value checks cannot run; the mass properties are then NaN, never a plausible number.

    ``jit(ellipsoid_volume)(1, -0.1, 1)`` used to return 5.31, the analytic continuation of the β-products.
    """
    one = jnp.ones(3)
    bad = {
        "e < 0": (one, -0.1, 1.0, 2.0, 1.0),
        "n < 0": (one, 1.0, -0.1, 2.0, 1.0),
        "a <= 0": (jnp.array([1.0, -1.0, 1.0]), 1.0, 1.0, 2.0, 1.0),
        "a = 0": (jnp.array([1.0, 0.0, 1.0]), 1.0, 1.0, 2.0, 1.0),
        "alpha < 1": (one, 1.0, 1.0, 0.5, 1.0),
        "density <= 0": (one, 1.0, 1.0, 2.0, -1.0),
    }
    vol = jax.jit(sq.ellipsoid_volume)
    tvol = jax.jit(sq.toroid_volume)
    ein = jax.jit(sq.ellipsoid_inertia)
    tin = jax.jit(sq.toroid_inertia)
    emom = jax.jit(sq.ellipsoid_second_moments)
    tmom = jax.jit(sq.toroid_second_moments)
    for label, (a, e, n, al, rho) in bad.items():
        outs = [tin(a, al, e, n, rho)]  # the toroid depends on every parameter
        if label != "alpha < 1":  # the ellipsoid has no alpha
            outs.append(ein(a, e, n, rho))
        if label != "density <= 0":  # volumes and moments have no density
            outs += [tvol(a, al, e, n), tmom(a, al, e, n)]
            if label != "alpha < 1":
                outs += [vol(a, e, n), emom(a, e, n)]
        for out in outs:
            assert np.all(np.isnan(np.asarray(out))), f"{label}: {np.asarray(out)}"
    # valid values, the limits e = n = 0 and alpha = 1 included, are untouched
    assert float(vol(one, 0.0, 0.0)) == pytest.approx(8.0, rel=1e-14)
    assert float(tvol(one, 1.0, 1.0, 1.0)) == pytest.approx(2 * PI**2, rel=1e-14)
    assert np.all(np.isfinite(np.asarray(tin(one, 1.0, 0.0, 0.0, 1.0))))
    # and the gradient at the limit stays finite (the NaN branch is not differentiated)
    assert np.isfinite(float(jax.grad(vol, 1)(one, 0.0, 1.0)))


def _sqfinal_posn(a, n, e, u, v, alpha=None):
    """``sqellipsoidposn`` (with ``alpha``) and ``sqtoroidposn`` (without) of sqfinal.c, ported literally:
    ``sv = cos(v)``, ``pow()`` of the signed cosine/sine, ``sgn(0) = -1``, and the two bodies as printed."""
    cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.cos(v)  # sic: sv = cos(v)
    sgn = lambda x: np.where(x <= 0.0, -1.0, 1.0)  # noqa: E731
    with np.errstate(invalid="ignore"):
        ring = (alpha + cv**n) if alpha is not None else cv**n
        x = a[0] * ring * cu**e * sgn(cu) * sgn(cv)
        y = a[1] * ring * su**e * sgn(su) * sgn(cv)
        z = a[2] * sv**n * sgn(sv)
    return np.stack([x, y, z], -1)


def test_sqfinal_position_routines_as_printed_are_wrong(x64):
    """sqfinal.c's position routines: sv = cos(v), swapped bodies, NaN from pow() of negative bases.

    The official errata only say they "do not return any values"; the port shows their points are not on the
    surfaces, while the module's are.
    """
    a, e, n, al = np.array([1.0, 0.8, 0.6]), 0.7, 1.3, 2.0
    rng = np.random.default_rng(5)
    u, v = rng.uniform(0.05, 1.5, 200), rng.uniform(0.05, 1.5, 200)  # first octant: no negative bases
    f_E = lambda p: np.asarray(sq.ellipsoid_inside_outside(p, a, e, n))  # noqa: E731
    f_T = lambda p: np.asarray(sq.toroid_inside_outside(p, a, al, e, n))  # noqa: E731
    # the module's surfaces are on their zero sets
    assert np.max(np.abs(f_E(np.asarray(sq.ellipsoid_surface(u, v, a, e, n))))) < 1e-12
    assert np.max(np.abs(f_T(np.asarray(sq.toroid_surface(u, v, a, al, e, n))))) < 1e-12
    # "sqellipsoidposn" uses alpha: its points are far from the ellipsoid ...
    pe = _sqfinal_posn(a, n, e, u, v, alpha=al)
    assert np.min(np.abs(f_E(pe))) > 0.1
    # ... and, with sv = cos(v), not on the toroid either; with sin(v) restored they would be
    assert np.median(np.abs(f_T(pe))) > 0.1
    fixed = pe.copy()
    fixed[:, 2] = a[2] * np.sin(v) ** n
    assert np.max(np.abs(f_T(fixed))) < 1e-12
    # "sqtoroidposn" is the ellipsoid's formula, again with z from cos(v)
    pt = _sqfinal_posn(a, n, e, u, v)
    assert np.median(np.abs(f_T(pt))) > 0.1 and np.median(np.abs(f_E(pt))) > 0.1
    fixed = pt.copy()
    fixed[:, 2] = a[2] * np.sin(v) ** n
    assert np.max(np.abs(f_E(fixed))) < 1e-12
    # pow() of a negative base with a fractional exponent: NaN outside the first octant
    assert np.all(np.isnan(_sqfinal_posn(a, n, e, np.array([2.5]), np.array([0.3]))[:, 0]))
    assert np.all(np.isfinite(np.asarray(sq.ellipsoid_surface(2.5, 0.3, a, e, n))))


def test_beta_arguments_must_be_positive_and_the_limits_need_xbeta(x64):
    """Appendix C calls the arguments of B "nonnegative" (p. 151): B(0, y) diverges, e B(e/2, e/2) is 0 · inf."""
    assert np.isinf(ss.beta(0.0, 1.0)) and np.isinf(ss.beta(0.0, 0.5))
    with np.errstate(invalid="ignore"):
        assert np.isnan(0.0 * ss.beta(0.0, 0.0))
    assert float(sq.xbeta(0.0, 0.5, 0.5)) == 4.0  # the limit of e B(e/2, e/2)
    np.testing.assert_allclose(float(sq.xbeta(1e-9, 0.5, 0.5)), 1e-9 * ss.beta(5e-10, 5e-10), rtol=1e-8)


def test_varying_density_needs_ten_integrals_and_eight_separate_octants(x64):
    """GG III.8, p. 154. With ρ = ρ0 (1 + b·x): the eight octant pieces differ (they must be computed
    separately, as the gem says), the first moments do not vanish, and the tensor about the centre of mass has
    products of inertia. So the gem's "seven quantities" (mass and six tensor entries) are ten: 1 + 3 + 6.
    Monte Carlo with standard errors (α ≈ 1e-5 per comparison), and the closed forms of the solution.
    """
    a, e, n, rho0, b = jnp.array([0.8, 1.3, 0.6]), 0.7, 1.4, 2.0, jnp.array([0.4, 0.3, -0.3])
    N = 400_000
    p = jax.random.uniform(jax.random.key(84), (N, 3), minval=-1.0, maxval=1.0) * a
    inside = np.asarray(jax.jit(sq.ellipsoid_inside_outside)(p, a, e, n) < 0)
    p = np.asarray(p)
    box = float(jnp.prod(2 * a))
    w_const = inside * box * rho0
    w_ramp = w_const * (1 + p @ np.asarray(b))
    octant = (p > 0) @ np.array([1, 2, 4])

    def octant_masses(w):
        vals = np.array([np.sum(w * (octant == k)) / N for k in range(8)])
        ses = np.array([np.std(w * (octant == k)) / np.sqrt(N) for k in range(8)])
        return vals, ses

    m_const, se_const = octant_masses(w_const)
    V = float(sq.ellipsoid_volume(a, e, n))
    assert np.all(np.abs(m_const - rho0 * V / 8) < 4.5 * se_const)  # constant density: eight equal pieces
    m_ramp, se_ramp = octant_masses(w_ramp)
    assert np.ptp(m_ramp) > 20 * se_ramp.max()  # the ramp: eight different pieces
    # the closed forms (the notebook exercise's solution) against Monte Carlo for all ten integrals
    i = np.asarray(sq.ellipsoid_second_moments(a, e, n))
    M, first = rho0 * V, rho0 * np.asarray(b) * i
    S = rho0 * np.diag(i)
    f = np.concatenate([w_ramp[:, None], w_ramp[:, None] * p, (w_ramp[:, None, None] * p[:, :, None] * p[:, None, :])[:, *np.triu_indices(3)]], 1)
    exact = np.concatenate([[M], first, S[np.triu_indices(3)]])
    z = (f.mean(0) - exact) / (f.std(0) / np.sqrt(N))
    assert np.all(np.abs(z) < 4.5), z
    assert np.all(np.abs(first) > 10 * (f.std(0) / np.sqrt(N))[1:4])  # the three first moments are not zero
    c = first / M
    I_c = np.diag(np.trace(S) - np.diag(S)) - M * (c @ c * np.eye(3) - np.outer(c, c))
    off = ~np.eye(3, dtype=bool)
    assert np.all(np.abs(I_c[off]) > 1e-3)  # products of inertia about the centre of mass
    # negative control: the gem's seven (mass and the tensor about the origin) give a wrong tensor about c
    I_origin = np.diag(np.trace(S) - np.diag(S))
    assert not np.allclose(I_origin, I_c, atol=1e-3)
