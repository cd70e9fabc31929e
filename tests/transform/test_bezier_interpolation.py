"""Tests for gems.transform.bezier_interpolation (GG III.7, Elber)."""

from __future__ import annotations

import math
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy.interpolate import BPoly

from gems.transform import bezier_interpolation as bi

# The integer tables of the gem's C code, bzrinter.c (GG III.7, p. 136), verbatim: table IB{k+1}
# serves degree k; each row is (common denominator, numerators...). These are golden values from
# the book's code, not from this module.
C_TABLES = {
    1: [[1, 1, 0], [1, 0, 1]],
    2: [[1, 1, 0, 0], [2, -1, 4, -1], [1, 0, 0, 1]],
    3: [[1, 1, 0, 0, 0], [6, -5, 18, -9, 2], [6, 2, -9, 18, -5], [1, 0, 0, 0, 1]],
    4: [[1, 1, 0, 0, 0, 0], [12, -13, 48, -36, 16, -3], [18, 13, -64, 120, -64, 13], [12, -3, 16, -36, 48, -13],
        [1, 0, 0, 0, 0, 1]],
    5: [[1, 1, 0, 0, 0, 0, 0], [60, -77, 300, -300, 200, -75, 12], [240, 269, -1450, 2950, -2300, 925, -154],
        [240, -154, 925, -2300, 2950, -1450, 269], [60, 12, -75, 200, -300, 300, -77], [1, 0, 0, 0, 0, 0, 1]],
    6: [[1, 1, 0, 0, 0, 0, 0, 0], [60, -87, 360, -450, 400, -225, 72, -10],
        [150, 227, -1332, 3015, -3080, 1845, -612, 87], [200, -227, 1512, -4185, 6000, -4185, 1512, -227],
        [150, 87, -612, 1845, -3080, 3015, -1332, 227], [60, -10, 72, -225, 400, -450, 360, -87],
        [1, 0, 0, 0, 0, 0, 0, 1]],
    7: [[1, 1, 0, 0, 0, 0, 0, 0, 0], [420, -669, 2940, -4410, 4900, -3675, 1764, -490, 60],
        [7560, 14318, -90846, 228879, -288610, 229320, -113778, 32291, -4014],
        [25200, -42881, 313012, -960351, 1568980, -1409975, 750876, -223097, 26836],  # sic, see test_c_typo
        [25200, 28636, -223097, 750876, -1409975, 1568980, -960351, 313012, -42881],
        [7560, -4014, 32291, -113778, 229320, -288610, 228879, -90846, 14318],
        [420, 60, -490, 1764, -3675, 4900, -4410, 2940, -669], [1, 0, 0, 0, 0, 0, 0, 0, 1]],
    8: [[1, 1, 0, 0, 0, 0, 0, 0, 0, 0], [840, -1443, 6720, -11760, 15680, -14700, 9408, -3920, 960, -105],
        [8820, 19939, -135936, 379008, -568064, 561960, -370944, 157696, -39168, 4329],
        [17640, -40953, 324544, -1096144, 2030784, -2229500, 1563968, -691824, 176704, -19939],
        [22050, 40953, -349184, 1298304, -2731008, 3503920, -2731008, 1298304, -349184, 40953],
        [17640, -19939, 176704, -691824, 1563968, -2229500, 2030784, -1096144, 324544, -40953],
        [8820, 4329, -39168, 157696, -370944, 561960, -568064, 379008, -135936, 19939],
        [840, -105, 960, -3920, 9408, -14700, 15680, -11760, 6720, -1443], [1, 0, 0, 0, 0, 0, 0, 0, 0, 1]],
}
TYPO = (7, 3, 7)  # degree 7, row 3, numerator index 7 (0-based, after the denominator): C has 26836


def _exact_M(k, nodes=None):
    """M_ji = C(k,i) (1-t_j)^(k-i) t_j^i in Fractions, written out independently of the module."""
    ts = [Fraction(j, k) for j in range(k + 1)] if nodes is None else [Fraction(x) for x in nodes]
    return [[math.comb(k, i) * (1 - t) ** (k - i) * t**i for i in range(k + 1)] for t in ts]


def _matmul(A, B):
    return [[sum(a * b for a, b in zip(row, col)) for col in zip(*B)] for row in A]


def _c_interp_float32(V, table):
    """bzrinter.c's BzrCrvInterp in float32: R += (Input[i] * Interp[i+1]) / Denom, one coordinate."""
    V = np.asarray(V, np.float32)
    out = []
    for row in table:
        den, nums = np.float32(row[0]), row[1:]
        r = np.float32(0)
        for v, n in zip(V, nums):
            r = np.float32(r + np.float32(v * np.float32(n)) / den)
        out.append(r)
    return np.array(out, np.float32)


# ------------------------------------------------------------------ exact tables


@pytest.mark.parametrize("k", range(1, 13))
def test_exact_inverse_times_M_is_identity(k):
    inv = bi.exact_inverse(k)
    eye = [[Fraction(int(i == j)) for j in range(k + 1)] for i in range(k + 1)]
    assert _matmul(_exact_M(k), [list(r) for r in inv]) == eye
    assert _matmul([list(r) for r in inv], _exact_M(k)) == eye


def test_equation_6_closed_form_of_M():
    # Eq. (6): M_ji = k! (k-j)^(k-i) j^i / (i! (k-i)! k^k), against the Bernstein definition.
    for k in range(1, 10):
        M = _exact_M(k)
        for j in range(k + 1):
            for i in range(k + 1):
                eq6 = Fraction(math.factorial(k) * (k - j) ** (k - i) * j**i, math.factorial(i) * math.factorial(k - i) * k**k)
                assert M[j][i] == eq6


def test_exact_inverse_for_other_rational_nodes():
    nodes = ["0", "1/5", "1/2", "2/3", "1"]
    inv = bi.exact_inverse(4, nodes)
    eye = [[Fraction(int(i == j)) for j in range(5)] for i in range(5)]
    assert _matmul(_exact_M(4, nodes), [list(r) for r in inv]) == eye


@pytest.mark.parametrize("k", sorted(C_TABLES))
def test_integer_tables_reproduce_bzrinter_c(k):
    ours = [list(r) for r in bi.integer_table(k)]
    c = [list(r) for r in C_TABLES[k]]
    if k == TYPO[0]:
        _, row, col = TYPO
        assert c[row][1 + col] == 26836 and ours[row][1 + col] == 28636
        c[row][1 + col] = 28636
    assert ours == c


def test_every_row_of_the_inverse_sums_to_one():
    # The Bernstein basis sums to 1, so M 1 = 1 and M⁻¹ 1 = 1.
    for k in range(1, 16):
        for row in bi.exact_inverse(k):
            assert sum(row) == 1
        for row in bi.integer_table(k):
            assert sum(row[1:]) == row[0]


def test_module_table_corrects_the_c_typo_and_what_the_typo_does(x64):
    """The module's IB8 against the printed one: the module's row 3 is sound and the printed entry costs V_7/14."""
    k, row, col = TYPO
    ours = [list(r) for r in bi.integer_table(k)]
    printed = C_TABLES[k]
    # The module's row 3 sums to its denominator and mirrors row 4; the printed row does neither.
    assert ours[row][1 + col] == 28636 and printed[row][1 + col] == 26836
    assert sum(ours[row][1:]) == ours[row][0] == 25200 and sum(printed[row][1:]) == 23400
    assert all(ours[i][1 + j] == ours[k - i][1 + k - j] for i in range(k + 1) for j in range(k + 1))
    # M(j/7) from the module times the printed table is I except in column 7, which is off by
    # -B_3^7(j/7) / 14 in row j: the printed inverse maps V_7 wrongly, and only V_7.
    M = np.asarray(bi.bernstein_matrix(bi.equispaced_nodes(k)))
    Minv_printed = np.array([[n / r[0] for n in r[1:]] for r in printed])
    defect = M @ Minv_printed - np.eye(k + 1)
    b3 = np.array([math.comb(7, 3) * (j / 7) ** 3 * (1 - j / 7) ** 4 for j in range(8)])
    np.testing.assert_allclose(defect[:, 7], -b3 / 14, atol=1e-13)
    np.testing.assert_allclose(defect[:, :7], 0, atol=1e-13)
    # The module's output against the C routine replayed in float32 with the printed table: P_3 differs
    # by -V_7/14, every other control point agrees to float32 rounding; with the module's own integer
    # table the same C routine reproduces the module's control points.
    V = np.array([0.3, -1.0, 2.0, 0.5, 1.5, -0.7, 0.2, 1.0], np.float32)
    P_module = np.asarray(bi.interpolating_control_points(jnp.asarray(V, jnp.float64)))
    scale = np.max(np.abs(P_module))
    np.testing.assert_allclose(_c_interp_float32(V, ours), P_module, rtol=0, atol=4e-7 * scale)
    diff = _c_interp_float32(V, printed) - P_module
    np.testing.assert_allclose(diff[3], -V[7] / 14, rtol=0, atol=4e-7 * scale)
    assert np.max(np.abs(np.delete(diff, 3))) < 4e-7 * scale
    # The module's curve passes through the data; the printed table's misses each interior node.
    t = bi.equispaced_nodes(k)
    hit = np.asarray(bi.de_casteljau(P_module, t)) - V
    miss = np.asarray(bi.de_casteljau(jnp.asarray(_c_interp_float32(V, printed), jnp.float64), t)) - V
    assert np.max(np.abs(hit)) < 1e-12
    np.testing.assert_allclose(miss, -b3 * V[7] / 14, rtol=0, atol=4e-6)
    assert np.all(np.abs(miss[1:7]) > 5e-4) and abs(miss[0]) < 1e-6 and abs(miss[7]) < 1e-6


def test_32_bit_claim_holds_through_degree_10_and_fails_at_11():
    # GG III.7, p. 136: the tables are held in 32-bit longs. The C code stops at degree 8; the
    # numbers would still fit in int32 through degree 10 and no longer at degree 11.
    def biggest(k):
        return max(abs(x) for row in bi.integer_table(k) for x in row)

    assert all(biggest(k) < 2**31 for k in range(1, 11))
    assert biggest(11) >= 2**31
    assert biggest(8) == 3503920 and max(r[0] for r in bi.integer_table(8)) == 22050  # the IB9 extremes
    # The C routine multiplies float * long, which converts the long to float: every number of the
    # module's tables is exact in float32 through degree 8 (the C code's last), not at degree 9.
    def exact_in_float32(k):
        return all(int(np.float32(x)) == x for row in bi.integer_table(k) for x in row)

    assert all(exact_in_float32(k) for k in range(1, 9))
    assert not exact_in_float32(9) and biggest(9) >= 2**24


def test_inverse_matrix_is_the_exact_inverse_correctly_rounded(x64):
    # inverse_matrix(k, dtype) is exact_inverse(k) rounded to nearest: no float entry has a neighbour closer
    # to the exact rational. (exact_inverse itself is checked against M in Fractions above.)
    for dt in (np.float32, np.float64):
        for k in range(1, 15):
            A = np.asarray(bi.inverse_matrix(k, dt))
            assert A.dtype == dt
            for i, row in enumerate(bi.exact_inverse(k)):
                for j, x in enumerate(row):
                    a = A[i, j]
                    err = abs(Fraction(float(a)) - x)
                    for nb in (np.nextafter(a, dt(np.inf)), np.nextafter(a, dt(-np.inf))):
                        assert err <= abs(Fraction(float(nb)) - x), (dt, k, i, j)


# ------------------------------------------------------------------ basis, matrix, interpolation


def test_bernstein_basis_matches_binomial_formula_and_partition_of_unity(x64):
    t = jnp.linspace(-0.25, 1.25, 31)
    for k in (1, 2, 5, 9):
        B = np.asarray(bi.bernstein_basis(k, t))
        ref = np.stack([math.comb(k, i) * np.asarray(t) ** i * (1 - np.asarray(t)) ** (k - i) for i in range(k + 1)], -1)
        np.testing.assert_allclose(B, ref, atol=1e-13)
        np.testing.assert_allclose(B.sum(-1), 1.0, atol=1e-13)
        inside = (np.asarray(t) >= 0) & (np.asarray(t) <= 1)
        assert np.all(B[inside] >= 0)


def test_bernstein_maximum_is_at_i_over_k(x64):
    # GG III.7, p. 135: B_i^k has its maximum at t = i/k.
    t = jnp.linspace(0.0, 1.0, 10001)
    for k in (3, 6, 10):
        B = np.asarray(bi.bernstein_basis(k, t))
        np.testing.assert_allclose(np.asarray(t)[B.argmax(0)], np.arange(k + 1) / k, atol=1e-4)


def test_bernstein_matrix_matches_exact_M(x64):
    for k in (2, 7, 12):
        M = np.asarray(bi.bernstein_matrix(bi.equispaced_nodes(k)))
        ref = np.array([[float(x) for x in row] for row in _exact_M(k)])
        np.testing.assert_allclose(M, ref, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("k", [1, 3, 7, 10])
def test_curve_passes_through_the_data_at_the_nodes(k, x64):
    V = jax.random.normal(jax.random.key(k), (5, k + 1, 3))
    P = bi.interpolating_control_points(V)
    B = bi.de_casteljau(P[:, None], bi.equispaced_nodes(k))
    np.testing.assert_allclose(B, V, atol=1e-12)
    # End points: P_0 = V_0 and P_k = V_k exactly.
    np.testing.assert_array_equal(P[:, 0], V[:, 0])
    np.testing.assert_array_equal(P[:, -1], V[:, -1])


def test_against_scipy_bpoly_and_power_basis(x64):
    k = 6
    V = np.asarray(jax.random.normal(jax.random.key(0), (k + 1, 2)))
    P = np.asarray(bi.interpolating_control_points(V))
    t = np.linspace(0, 1, 101)
    ours = np.asarray(bi.de_casteljau(P, t))
    scipy_curve = BPoly(P[:, None, :], [0.0, 1.0])
    np.testing.assert_allclose(ours, scipy_curve(t), atol=1e-12)
    np.testing.assert_allclose(scipy_curve(np.arange(k + 1) / k), V, atol=1e-12)
    # The interpolating polynomial is unique: power-basis fit through the same nodes.
    for c in range(2):
        coef = np.polyfit(np.arange(k + 1) / k, V[:, c], k)
        np.testing.assert_allclose(ours[:, c], np.polyval(coef, t), atol=1e-9)


def test_de_casteljau_against_bpoly_random_curves(dtype):
    key = jax.random.key(3)
    P = jax.random.normal(key, (4, 9, 3), dtype=dtype)
    t = jnp.linspace(0, 1, 17, dtype=dtype)
    ours = bi.de_casteljau(P[:, None], t)
    assert ours.shape == (4, 17, 3) and ours.dtype == dtype
    ref = BPoly(np.moveaxis(np.asarray(P, np.float64), 1, 0)[:, None], [0.0, 1.0])(np.asarray(t, np.float64))
    np.testing.assert_allclose(np.asarray(ours), np.moveaxis(ref, 0, 1), atol=2e-6 if dtype == jnp.float32 else 1e-13)


def test_hodograph_is_the_derivative(x64):
    P = jax.random.normal(jax.random.key(5), (6, 2))
    t = jnp.linspace(0, 1, 11)
    d_ours = bi.de_casteljau(bi.hodograph(P), t)
    d_jax = jax.vmap(jax.jacfwd(lambda s: bi.de_casteljau(P, s)))(t)
    np.testing.assert_allclose(d_ours, d_jax, atol=1e-12)
    np.testing.assert_allclose(d_ours, BPoly(np.asarray(P)[:, None], [0, 1]).derivative()(np.asarray(t)), atol=1e-12)


def test_solve_path_with_equispaced_nodes_equals_table_path(x64):
    V = jax.random.normal(jax.random.key(1), (3, 8, 2))
    a = bi.interpolating_control_points(V)
    b = bi.interpolating_control_points(V, bi.equispaced_nodes(7))
    np.testing.assert_allclose(a, b, atol=1e-10)


def test_chebyshev_nodes_better_conditioned_and_no_runge(x64):
    for k in (6, 16):
        ce = np.linalg.cond(np.asarray(bi.bernstein_matrix(bi.equispaced_nodes(k))))
        cc = np.linalg.cond(np.asarray(bi.bernstein_matrix(bi.chebyshev_nodes(k))))
        assert cc < ce
    # Runge's function 1/(1 + 25 x²) on x in [-1, 1], mapped to t in [0, 1].
    k = 16
    f = lambda t: 1 / (1 + 25 * (2 * t - 1) ** 2)  # noqa: E731
    tt = jnp.linspace(0, 1, 2001)
    errs = {}
    for name, nodes in (("equi", bi.equispaced_nodes(k)), ("cheb", bi.chebyshev_nodes(k))):
        V = f(nodes)[:, None]
        curve = bi.interpolate(V, tt, nodes=None if name == "equi" else nodes)[:, 0]
        np.testing.assert_allclose(bi.interpolate(V, nodes, nodes)[:, 0], V[:, 0], atol=1e-9)
        errs[name] = float(jnp.max(jnp.abs(curve - f(tt))))
    assert errs["equi"] > 10 and errs["cheb"] < 0.05  # the classical values: ≈ 14.4 and ≈ 0.03
    cn = np.asarray(bi.chebyshev_nodes(9))
    np.testing.assert_allclose(cn, (1 - np.cos(np.pi * np.arange(10) / 9)) / 2, atol=1e-15)
    np.testing.assert_array_equal(cn + cn[::-1], 1.0)


def test_conditioning_grows_geometrically():
    # cond_2(M) = |M|_2 |M⁻¹|_2 from the exact matrices (each rounded once), reliable at any k.
    def cond(k):
        M = np.array([[float(x) for x in r] for r in _exact_M(k)])
        Minv = np.array([[float(x) for x in r] for r in bi.exact_inverse(k)])
        return np.linalg.norm(M, 2) * np.linalg.norm(Minv, 2)

    conds = [cond(k) for k in range(2, 21)]
    ratios = np.array(conds[1:]) / np.array(conds[:-1])
    assert np.all(ratios > 2.0) and np.all(ratios < 3.0)
    np.testing.assert_allclose(conds[3 - 2], 5.05, rtol=1e-2)  # notes: cond_2(M) = 5.05 at k = 3, 458 at k = 8
    np.testing.assert_allclose(conds[8 - 2], 458, rtol=1e-2)


def test_float32_error_is_bounded_by_conditioning():
    # float32 residual at the nodes, relative to |V|, stays below cond(M) · eps_32 · k-ish factor.
    for k in (4, 12):
        V = jax.random.uniform(jax.random.key(k), (64, k + 1, 1), minval=-1, maxval=1)
        P = bi.interpolating_control_points(V)
        assert P.dtype == jnp.float32
        res = float(jnp.max(jnp.abs(bi.de_casteljau(P[:, None], bi.equispaced_nodes(k, jnp.float32)) - V)))
        Minf = float(np.abs(np.array([[float(x) for x in r] for r in bi.exact_inverse(k)])).sum(1).max())
        assert res < 4 * (k + 1) * Minf * np.finfo(np.float32).eps


# ------------------------------------------------------------------ jit / vmap / grad


def test_jit_and_vmap_agree_with_eager(dtype):
    V = jax.random.normal(jax.random.key(2), (7, 5, 2), dtype=dtype)
    t = jnp.linspace(0, 1, 9, dtype=dtype)
    eager = bi.interpolate(V[:, None], t)
    jitted = jax.jit(bi.interpolate)(V[:, None], t)
    vmapped = jax.vmap(lambda v: bi.interpolate(v[None], t))(V)
    tol = 1e-5 if dtype == jnp.float32 else 1e-12
    np.testing.assert_allclose(jitted, eager, atol=tol)
    np.testing.assert_allclose(vmapped, eager, atol=tol)
    assert eager.dtype == dtype
    nodes = bi.chebyshev_nodes(4, dtype)
    e2 = bi.interpolating_control_points(V, nodes)
    j2 = jax.jit(bi.interpolating_control_points)(V, nodes)
    v2 = jax.vmap(bi.interpolating_control_points, in_axes=(0, None))(V, nodes)
    np.testing.assert_allclose(j2, e2, atol=tol)
    np.testing.assert_allclose(v2, e2, atol=tol)


def test_gradients(x64):
    P = jax.random.normal(jax.random.key(4), (5, 2))
    check_grads(lambda p, t: bi.de_casteljau(p, t), (P, jnp.array([0.0, 0.3, 1.0])), order=1, modes=["fwd", "rev"])
    check_grads(lambda t: bi.bernstein_basis(4, t), (jnp.array([0.0, 0.5, 1.0]),), order=1, modes=["rev"])
    V = jax.random.normal(jax.random.key(6), (5, 2))
    check_grads(bi.interpolating_control_points, (V,), order=1)
    check_grads(lambda n: bi.interpolating_control_points(V, n), (jnp.array([0.0, 0.2, 0.55, 0.8, 1.0]),), order=1)
    # Structured points: the gem's nodes themselves (where the solve path meets the table path), and the
    # end parameters t = 0, 1 where the basis has its zeros of highest order.
    check_grads(lambda n: bi.interpolating_control_points(V, n), (bi.equispaced_nodes(4),), order=1, modes=["rev"])
    k = 5
    ts = jnp.array([0.0, 1 / k, 0.5, 1.0])
    dB = jax.vmap(jax.jacfwd(lambda s: bi.bernstein_basis(k, s)))(ts)
    low = np.asarray(bi.bernstein_basis(k - 1, ts))
    analytic = k * (np.pad(low, ((0, 0), (1, 0))) - np.pad(low, ((0, 0), (0, 1))))  # k (B_{i-1}^{k-1} - B_i^{k-1})
    np.testing.assert_allclose(dB, analytic, atol=1e-12)
    # P is linear in V with Jacobian M⁻¹ (per coordinate).
    J = jax.jacobian(lambda v: bi.interpolating_control_points(v[:, None])[:, 0])(V[:, 0])
    exact = np.array([[float(x) for x in r] for r in bi.exact_inverse(4)])
    np.testing.assert_allclose(J, exact, atol=1e-14)


# ------------------------------------------------------------------ bad inputs


def test_bad_inputs():
    with pytest.raises(ValueError, match="degree"):
        bi.exact_inverse(0)
    with pytest.raises(ValueError):
        bi.exact_inverse(2.5)
    with pytest.raises(ValueError, match="distinct"):
        bi.exact_inverse(2, ["0", "1/2", "1/2"])
    with pytest.raises(ValueError, match="needs 3 nodes"):
        bi.exact_inverse(2, ["0", "1"])
    with pytest.raises(ValueError, match="rationals"):
        bi.exact_inverse(1, ["zero", "1"])
    with pytest.raises(ValueError, match=r"\(\.\.\., k \+ 1, d\) or \(k \+ 1,\)"):
        bi.interpolating_control_points(jnp.ones(()))  # 1-D is a scalar curve; 0-D is nothing
    with pytest.raises(ValueError, match="at least 2"):
        bi.interpolating_control_points(jnp.ones(1))
    with pytest.raises(ValueError, match="at least 2"):
        bi.interpolating_control_points(jnp.ones((1, 3)))
    with pytest.raises(ValueError, match="nodes must have shape"):
        bi.interpolating_control_points(jnp.ones((4, 3)), jnp.linspace(0, 1, 5))
    with pytest.raises(ValueError, match="distinct"):
        bi.interpolating_control_points(jnp.ones((4, 3)), jnp.array([0.0, 0.5, 0.5, 1.0]))
    with pytest.raises(ValueError):
        bi.de_casteljau(jnp.ones((1, 2)), 0.5)
    with pytest.raises(ValueError):
        bi.bernstein_basis(0, 0.5)
    with pytest.raises(ValueError):
        bi.bernstein_matrix(jnp.array([0.5]))
    with pytest.raises(ValueError):
        bi.interpolating_control_points(jnp.ones((3, 2), jnp.complex64))


def test_repeated_nodes_under_jit_give_nonfinite():
    out = jax.jit(bi.interpolating_control_points)(jnp.ones((4, 1)), jnp.array([0.0, 0.5, 0.5, 1.0]))
    assert not np.all(np.isfinite(np.asarray(out)))


# ------------------------------------------------------------------ new (issue 8)


def test_near_repeated_nodes_warn_and_report_the_condition_number(x64):
    import warnings

    V = jnp.array([[0.0], [1.0], [2.0], [3.0]])
    bad = jnp.array([0.0, 0.5, 0.5 + 1e-15, 1.0])
    with pytest.warns(bi.IllConditionedWarning, match=r"cond"):
        P = bi.interpolating_control_points(V, bad)
    assert np.max(np.abs(np.asarray(P))) > 1e14  # the garbage that used to come back silently
    c = float(bi.condition_number(bad))
    assert 1e14 < c < 1e16
    np.testing.assert_allclose(float(bi.condition_number(jnp.array([0.0, 0.5, 0.5 + 1e-9, 1.0]))),
                               np.linalg.cond(np.asarray(bi.bernstein_matrix(jnp.array([0.0, 0.5, 0.5 + 1e-9, 1.0])))), rtol=1e-6)
    # well-separated nodes do not warn
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bi.interpolating_control_points(V, jnp.array([0.0, 0.3, 0.6, 1.0]))
        bi.interpolating_control_points(V, jnp.array([0.0, 0.5, 0.5 + 1e-9, 1.0]))  # cond 1.4e9: 7 digits left


def test_scalar_curves_accept_1d_data(x64):
    V = jnp.array([0.3, -1.0, 2.0, 0.5, 1.5])
    P = bi.interpolating_control_points(V)
    assert P.shape == (5,)
    np.testing.assert_allclose(P, bi.interpolating_control_points(V[:, None])[:, 0], atol=0)
    t = jnp.linspace(0, 1, 7)
    assert bi.de_casteljau(P, t).shape == (7,)
    np.testing.assert_allclose(bi.de_casteljau(P, bi.equispaced_nodes(4)), V, atol=1e-13)
    np.testing.assert_allclose(bi.interpolate(V, t), bi.interpolate(V[:, None], t)[:, 0], atol=0)
    assert bi.hodograph(P).shape == (4,)
    nodes = bi.chebyshev_nodes(4)
    np.testing.assert_allclose(bi.de_casteljau(bi.interpolating_control_points(V, nodes), nodes), V, atol=1e-13)
    assert bi.de_casteljau(P, 0.5).shape == ()
    np.testing.assert_allclose(jax.jit(bi.interpolate)(V, t), bi.interpolate(V, t), atol=1e-13)
    np.testing.assert_allclose(jax.vmap(bi.interpolating_control_points)(jnp.stack([V, 2 * V])), jnp.stack([P, 2 * P]), atol=1e-13)


def test_nonfinite_nodes_raise():
    with pytest.raises(ValueError, match="finite"):
        bi.interpolating_control_points(jnp.ones((3, 1)), jnp.array([0.0, jnp.nan, 1.0]))


def test_p_i_is_most_influenced_by_v_i_only_one_way(x64):
    # GG III.7, p. 135: "B_i^k maximum is at i/k. Therefore, P_i is most influenced from V_i".
    # Forward, true for every degree: in row j of M (V_j = sum_i M_ji P_i) the largest weight is on P_j
    # (the mode of the binomial distribution with p = j/k is j).
    for k in range(1, 21):
        M = _exact_M(k)
        assert all(max(range(k + 1), key=lambda i: M[j][i]) == j for j in range(k + 1))
        assert all(M[j][j] > M[j][i] for j in range(k + 1) for i in range(k + 1) if i != j)  # strictly
    # Backward (what P_i depends on, P = M^-1 V): true through degree 5, false from degree 6, where the
    # largest weight of P_1 is on V_2 (k = 6) and drifts towards the middle as k grows.
    def dominant(k, i):
        row = [abs(x) for x in bi.exact_inverse(k)[i]]
        return [j for j, x in enumerate(row) if x == max(row)]

    assert all(i in dominant(k, i) for k in range(1, 6) for i in range(k + 1))
    assert dominant(6, 1) == [2] and dominant(8, 3) == [4] and dominant(12, 1) == [5]
    assert all(any(i not in dominant(k, i) for i in range(k + 1)) for k in range(6, 21))


def test_convex_hull_and_variation_diminishing(x64):
    # GG III.7, p. 133: the curve lies in the convex hull of its control polygon and crosses any line
    # no more often than the polygon does (scalar curves: any level c).
    t = jnp.linspace(0.0, 1.0, 2001)
    for seed, k in ((0, 3), (1, 6), (2, 9)):
        P = jax.random.normal(jax.random.key(seed), (k + 1,))
        y = np.asarray(bi.de_casteljau(P, t))
        p = np.asarray(P)
        assert y.min() >= p.min() - 1e-12 and y.max() <= p.max() + 1e-12
        for c in np.linspace(p.min(), p.max(), 9)[1:-1]:
            crossings = np.sum(np.diff(np.sign(y - c)) != 0)
            assert crossings <= np.sum(np.diff(np.sign(p - c)) != 0)


def test_degree_k_is_needed_and_enough(x64):
    # GG III.7, p. 134: k + 1 points need degree k: degree k - 1 fails for generic data (least squares
    # leaves a residual), degree k interpolates (M is square and nonsingular for distinct nodes).
    for k in (2, 5, 8):
        V = np.asarray(jax.random.normal(jax.random.key(k), (k + 1,)))
        nodes = bi.equispaced_nodes(k)
        low = np.asarray(bi.bernstein_basis(k - 1, nodes))  # (k + 1) x k
        _, res, rank, _ = np.linalg.lstsq(low, V, rcond=None)
        assert rank == k and res[0] > 1e-6
        assert np.linalg.matrix_rank(np.asarray(bi.bernstein_matrix(nodes))) == k + 1


def _primitives(jaxpr, out=None):
    """Names of every primitive in a jaxpr, sub-jaxprs (jit, scan, custom_linear_solve) included."""
    out = set() if out is None else out
    for eqn in jaxpr.eqns:
        out.add(eqn.primitive.name)
        for p in eqn.params.values():
            for q in p if isinstance(p, (tuple, list)) else [p]:
                sub = getattr(q, "jaxpr", q)
                sub = getattr(sub, "jaxpr", sub)
                if hasattr(sub, "eqns"):
                    _primitives(sub, out)
    return out


def test_table_path_is_one_product_and_the_solve_path_factors():
    # GG III.7, p. 134: solving Eq. (3) costs O(k^3) (an LU factorization); with the table, P is one
    # (k+1) x (k+1) product per coordinate and nothing else.
    V = jnp.ones((8, 3))
    table = _primitives(jax.make_jaxpr(bi.interpolating_control_points)(V).jaxpr)
    assert table == {"jit", "dot_general"}
    solve = _primitives(jax.make_jaxpr(lambda v, n: bi.interpolating_control_points(v, n))(V, bi.chebyshev_nodes(7)).jaxpr)
    assert {"lu", "triangular_solve"} <= solve


def test_bezier_curves_are_not_unimodal(x64):
    # GG III.7, p. 133 says Bézier curves "are unimodal"; the basis is (test_bernstein_maximum_is_at_i_over_k),
    # a curve is not: the degree-5 interpolant of zig-zag data has k - 1 = 4 interior extrema.
    t = jnp.linspace(0.0, 1.0, 20001)
    y = np.asarray(bi.interpolate(jnp.array([0.0, 1.0, -1.0, 1.0, -1.0, 0.0]), t))
    assert int(np.sum(np.diff(np.sign(np.diff(y))) != 0)) == 4


# ------------------------------------------------------------------ review of III.7 (issue 9): accuracy of the table path


def _inv_norm(k):
    return float(np.abs(np.array([[float(x) for x in r] for r in bi.exact_inverse(k)])).sum(1).max())


def test_table_path_error_on_constant_data_is_bounded_by_eps_times_inverse_norm(x64):
    # P = M^-1 V for V = 1 is exactly 1 (rows sum to one), so max|P| = 1 whatever k; the error is not a few
    # ulps of max|P| but up to about eps ||M^-1||_inf ||V||_inf (cancellation inside each dot product).
    import warnings

    for dtype, k in ((jnp.float32, 8), (jnp.float32, 12), (jnp.float64, 20), (jnp.float64, 30)):
        with warnings.catch_warnings():
            warnings.simplefilter("error", bi.IllConditionedWarning)  # none of these degrees warns
            P = np.asarray(bi.interpolating_control_points(jnp.ones(k + 1, dtype)), np.float64)
        bound = 4 * float(jnp.finfo(dtype).eps) * _inv_norm(k)
        assert np.max(np.abs(P - 1)) <= bound, (dtype, k)
    # the float64 degree-30 table is still good to about 1e-4 (the reviewer measured 8e-5)
    P30 = bi.interpolating_control_points(jnp.ones(31))
    assert float(jnp.max(jnp.abs(P30 - 1))) < 1e-3


def test_table_path_warns_when_eps_times_inverse_norm_exceeds_the_threshold(x64):
    # eps ||M^-1||_inf > 1e-2 from degree 14 in float32 (7.4e-3 at 13, 2.0e-2 at 14) and from degree 34 in
    # float64 (4.1e-3 at 33, 1.1e-2 at 34).
    import warnings

    for dtype, last_ok in ((jnp.float32, 13), (jnp.float64, 33)):
        eps = float(jnp.finfo(dtype).eps)
        assert eps * _inv_norm(last_ok) <= bi.WARN_RELATIVE_ERROR < eps * _inv_norm(last_ok + 1)
        with warnings.catch_warnings():
            warnings.simplefilter("error", bi.IllConditionedWarning)
            bi.interpolating_control_points(jnp.ones(last_ok + 1, dtype))
        with pytest.warns(bi.IllConditionedWarning, match=r"\|\|M\^-1\|\|"):
            bi.interpolating_control_points(jnp.ones(last_ok + 2, dtype))
        assert float(bi.table_error_bound(last_ok + 1, dtype)) == pytest.approx(eps * _inv_norm(last_ok + 1), rel=1e-12)
    # the reviewer's case: sin data, float32, degree 20: the curve misses the data by far more than 1e-2
    k = 20
    V = jnp.sin(3.0 * bi.equispaced_nodes(k, jnp.float32))
    with pytest.warns(bi.IllConditionedWarning):
        P = bi.interpolating_control_points(V)
    assert float(jnp.max(jnp.abs(bi.de_casteljau(P, bi.equispaced_nodes(k, jnp.float32)) - V))) > 1e-2


def test_table_path_degree_is_capped(x64):
    # beyond MAX_TABLE_DEGREE even float64 keeps no correct digit (eps64 ||M^-1||_inf > 1 from degree 39), and
    # the exact Gauss-Jordan inverse would take seconds: refuse at once instead.
    import time

    assert bi.MAX_TABLE_DEGREE == 38
    assert float(jnp.finfo(jnp.float64).eps) * _inv_norm(38) < 1
    t0 = time.perf_counter()
    for n in (40, 61):
        with pytest.raises(ValueError, match="MAX_TABLE_DEGREE|degree"):
            bi.interpolating_control_points(jnp.ones(n))
    with pytest.raises(ValueError, match="degree"):
        bi.inverse_matrix(39)
    assert time.perf_counter() - t0 < 1.0
    # the solve path (any nodes) is not capped by the table
    assert bi.interpolating_control_points(jnp.ones(41), bi.chebyshev_nodes(40)).shape == (41,)


@pytest.mark.parametrize("low", [jnp.float16, jnp.bfloat16])
def test_low_precision_floats_are_rejected(low):
    V = jnp.ones(13, low)
    with pytest.raises(ValueError, match="float32 or float64"):
        bi.interpolating_control_points(V)
    with pytest.raises(ValueError, match="float32 or float64"):
        bi.interpolating_control_points(jnp.ones(4), jnp.array([0.0, 0.3, 0.6, 1.0], low))
    with pytest.raises(ValueError, match="float32 or float64"):
        bi.de_casteljau(jnp.ones((4, 2), low), 0.5)
    with pytest.raises(ValueError, match="float32 or float64"):
        bi.de_casteljau(jnp.ones((4, 2)), jnp.asarray(0.5, low))
    with pytest.raises(ValueError, match="float32 or float64"):
        bi.bernstein_basis(3, jnp.asarray([0.5], low))
    with pytest.raises(ValueError, match="float32 or float64"):
        bi.hodograph(jnp.ones(4, low))
    with pytest.raises(ValueError, match="float32 or float64"):
        bi.equispaced_nodes(3, low)


def test_condition_number_of_repeated_nodes_is_inf(x64):
    assert float(bi.condition_number(jnp.array([0.0, 0.5, 0.5, 1.0]))) == np.inf
    assert float(jax.jit(bi.condition_number)(jnp.array([0.0, 1.0, 0.5, 1.0]))) == np.inf  # unsorted, under jit
    c = np.asarray(bi.condition_number(jnp.array([[0.0, 0.5, 0.5, 1.0], [0.0, 0.3, 0.6, 1.0]])))
    assert c[0] == np.inf and np.isfinite(c[1])
    assert np.isfinite(float(bi.condition_number(jnp.array([0.0, 0.5, 0.5 + 1e-15, 1.0]))))


def test_bad_degrees_and_inputs_are_rejected(x64):
    t = jnp.array([0.25, 0.5])
    for k in (3.0, True, np.float64(3.0), np.bool_(True), "3"):
        with pytest.raises(ValueError, match="integer"):
            bi.bernstein_basis(k, t)
        with pytest.raises(ValueError, match="integer"):
            bi.exact_inverse(k)
    assert bi.bernstein_basis(np.int64(3), t).shape == (2, 4)  # NumPy integers are fine
    with pytest.raises(ValueError, match="bool"):
        bi.interpolating_control_points(jnp.array([True, False, True]))
    with pytest.raises(ValueError, match="bool"):
        bi.de_casteljau(jnp.ones(3), True)
    with pytest.raises(ValueError, match="exact rationals"):
        bi.exact_inverse(2, [0, 0.1, 1])  # a binary float: 0.1 is not 1/10
    with pytest.raises(ValueError, match="exact rationals"):
        bi.exact_inverse(1, [0, np.float64(0.5)])
    with pytest.raises(ValueError, match="finite|exact rationals"):
        bi.exact_inverse(1, ["0", "inf"])
    with pytest.raises(ValueError, match="finite|exact rationals"):
        bi.exact_inverse(1, [0, float("inf")])
    with pytest.raises(ValueError, match="floating dtype"):
        bi.equispaced_nodes(3, jnp.int32)
    with pytest.raises(ValueError, match="floating dtype"):
        bi.chebyshev_nodes(3, jnp.int32)
    # what must keep working
    assert bi.exact_inverse(2, [0, Fraction(1, 3), "1"])[1][1] == Fraction(9, 4)
    assert bi.equispaced_nodes(3, jnp.float32).dtype == jnp.float32


def test_subdivision_by_de_casteljau(x64):
    # GG III.7, p. 133: Bézier curves are easy to subdivide. The first points of de Casteljau's rounds at s are
    # the control points of B on [0, s], the last points (reversed) those of B on [s, 1].
    def halves(P, s):
        left, right, level = [P[0]], [P[-1]], P
        for _ in range(P.shape[0] - 1):
            level = (1 - s) * level[:-1] + s * level[1:]
            left.append(level[0])
            right.append(level[-1])
        return np.stack(left), np.stack(right[::-1])

    u = np.linspace(0.0, 1.0, 7)
    for k, s in ((1, 0.5), (9, 0.77)):
        P = np.asarray(jax.random.normal(jax.random.key(k), (k + 1, 2)))
        L, R = halves(P, s)
        both = bi.de_casteljau(jnp.stack([L, R, P, P])[:, None], jnp.stack([u, u, s * u, s + (1 - s) * u]))
        np.testing.assert_allclose(both[0], both[2], atol=1e-12)
        np.testing.assert_allclose(both[1], both[3], atol=1e-12)
        np.testing.assert_allclose(L[-1], R[0], atol=1e-15)
