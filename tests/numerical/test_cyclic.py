"""Tests for gems.numerical.cyclic (Paeth, GG III II.5): every cycle against exact Python / NumPy references."""

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gems.numerical import cyclic as cy

# ------------------------------------------------------------------ pure-Python reference models


def py_orbit(step, state, n):
    out = []
    for _ in range(n):
        out.append(state)
        state = step(*state)
    return out


def ref_hex(a, b, c=-1):
    a = a + b
    return a, b - a + c


def ref_cycle24(a, b):
    a = (a - b) & 15
    return a, b ^ a


def ref_gf2(a, b, c):
    a ^= b
    b ^= c
    c ^= a
    return a, b, c


def first_return(states):
    """Least k >= 1 with states[k] == states[0] (states a list of tuples)."""
    return next(k for k in range(1, len(states)) if states[k] == states[0])


# ------------------------------------------------------------------ N = 2, 3


def test_two_cycle_errata_fix_and_printed_equation():
    np.testing.assert_array_equal(cy.two_cycle(5, 9, 6), [5, 9, 5, 9, 5, 9])
    # as printed (a := a - c) it runs away: 5, -9, -23, -37, ...
    np.testing.assert_array_equal(cy.two_cycle(5, 9, 4, printed=True), [5, -9, -23, -37])
    # Wirth's sieve distances 2, 4, 2, 4
    np.testing.assert_array_equal(cy.two_cycle(2, 4, 4), [2, 4, 2, 4])


def test_trigger3_columns_of_p68():
    st = np.asarray(cy.trigger3(4))
    np.testing.assert_array_equal(st[1:, 0], [1, 1, 0])  # r1: [1 1 0]
    np.testing.assert_array_equal(st[1:, 1], [0, 1, 1])  # r2: [0 1 1]
    np.testing.assert_array_equal(st[3], st[0])


def test_xor_cycle3_values_any_dtype_and_float_bit_patterns():
    np.testing.assert_array_equal(cy.xor_cycle3(10, 20, 30, 7), [10, 20, 30, 10, 20, 30, 10])
    rng = np.random.default_rng(0)
    v = rng.integers(-(2**31), 2**31, size=(3, 100), dtype=np.int64).astype(np.int32)
    out = np.asarray(cy.xor_cycle3(*v, 6))
    np.testing.assert_array_equal(out, np.concatenate([v, v]))
    u8 = np.asarray(cy.xor_cycle3(np.uint8(200), np.uint8(7), np.uint8(255), 3))
    assert u8.dtype == np.uint8 and list(u8) == [200, 7, 255]
    # floats ride along as bit patterns, losslessly (NaN payloads and -0.0 included)
    f = jnp.array([[1.5, -0.0, jnp.nan], [3e-38, jnp.inf, -2.25], [1e-45, 7.0, 0.1]], jnp.float32)
    bits = jax.lax.bitcast_convert_type(f, jnp.int32)
    back = jax.lax.bitcast_convert_type(cy.xor_cycle3(bits[0], bits[1], bits[2], 3), jnp.float32)
    np.testing.assert_array_equal(np.asarray(back).view(np.int32), np.asarray(f).view(np.int32))


def test_xor_cycle123():
    np.testing.assert_array_equal(cy.xor_cycle123(7), [1, 2, 3, 1, 2, 3, 1])


# ------------------------------------------------------------------ shears


@pytest.mark.parametrize("m,N", [(2, 1), (-2, 2), (-1, 3), (0, 4), (1, 6)])
@pytest.mark.parametrize("sign", [1, -1])
def test_shear_product_trace_det_and_minimal_period(m, N, sign):
    M = cy.shear_matrix(m, sign)
    assert np.trace(M) == m and round(np.linalg.det(M)) == 1
    X = np.array([[sign, 1], [0, 1]])
    Y = np.array([[1, 0], [m - 2 * sign, sign]])
    np.testing.assert_array_equal(Y @ X, M)
    if m in (2, -2):
        # the double root z = m/2 = ±1 is an N-th root of unity, but with the unit off-diagonal entry the
        # product is a Jordan block ±(I + nilpotent): infinite order, M^k = ±(I + k (M ∓ I))
        Nil = M - (m // 2) * np.eye(2, dtype=int)
        np.testing.assert_array_equal(Nil @ Nil, np.zeros((2, 2)))
        assert Nil.any() and cy.matrix_order(M, 60) == 0
        return
    assert cy.matrix_order(M) == N
    np.testing.assert_array_equal(np.linalg.matrix_power(M, N), np.eye(2, dtype=int))
    for k in range(1, N):
        assert not np.array_equal(np.linalg.matrix_power(M, k), np.eye(2, dtype=int))
    # the two-instruction register code reproduces the matrix powers, on a batch of starts
    starts = np.array([[1, 0], [0, 1], [3, -2], [-5, 7]])
    orb = np.asarray(cy.shear_orbit(m, sign, starts[:, 0], starts[:, 1], N + 1))
    for k in range(N + 1):
        np.testing.assert_array_equal(orb[k], starts @ np.linalg.matrix_power(M, k).T)


def test_linear_fractional_map_has_period_6():
    from fractions import Fraction

    F = lambda x: (2 * x - 1) / (x + 1)
    x = Fraction(3, 7)
    orb = [x]
    for _ in range(6):
        orb.append(F(orb[-1]))
    assert orb[6] == x and len(set(orb[:6])) == 6
    # it is the Moebius map of [[2, -1], [1, 1]], a multiple of an order-6 matrix of SL(2)
    A = np.array([[2, -1], [1, 1]])  # det 3: A / sqrt(3) is a turn by 30 degrees, so A^6 = -27 I (a Moebius identity)
    assert np.array_equal(np.linalg.matrix_power(A, 6), -27 * np.eye(2, dtype=int))


def test_quarter_turn_corrected_and_printed_signs():
    X = np.array([[1, 1], [0, 1]])
    Y = np.array([[1, 0], [-1, 1]])
    np.testing.assert_array_equal(X @ Y @ X, [[0, 1], [-1, 0]])  # not the printed [[0, -1], [1, 0]]
    Xm, Ym = np.array([[1, -1], [0, 1]]), np.array([[1, 0], [1, 1]])
    np.testing.assert_array_equal(Xm @ Ym @ Xm, [[0, -1], [1, 0]])
    pts = np.array([[1, 2], [-3, 5], [0, 0], [7, -1]])
    cw = np.asarray(cy.quarter_turn(pts[:, 0], pts[:, 1], 5))
    ccw = np.asarray(cy.quarter_turn(pts[:, 0], pts[:, 1], 5, clockwise=False))
    for k in range(5):
        np.testing.assert_array_equal(cw[k], pts @ np.linalg.matrix_power(X @ Y @ X, k).T)
        np.testing.assert_array_equal(ccw[k], pts @ np.linalg.matrix_power(Xm @ Ym @ Xm, k).T)


def test_hex_cycle_table_of_eq_6_2_and_seven_entry_tables():
    st = np.asarray(cy.hex_cycle(7))
    np.testing.assert_array_equal(st[:6, 0], [1, 2, 0, -3, -4, -2])
    np.testing.assert_array_equal(st[:6, 1], [1, -2, -3, -1, 2, 3])
    np.testing.assert_array_equal(st[6], st[0])
    assert len({tuple(s) for s in st[:6]}) == 6 and st[:, 1].min() >= -3 and st[:, 1].max() <= 3


def test_hex_cycle_matches_python_model_for_offsets_and_starts():
    starts = list(itertools.product(range(-4, 5), range(-4, 5)))
    a0 = np.array([s[0] for s in starts])
    b0 = np.array([s[1] for s in starts])
    for c in (-1, 0, 3, -7):
        got = np.asarray(cy.hex_cycle(7, a0, b0, c))
        for i, s in enumerate(starts):
            ref = py_orbit(lambda a, b: ref_hex(a, b, c), s, 7)
            np.testing.assert_array_equal(got[:, i], np.array(ref))
            assert first_return(ref) == (1 if s == (c, 0) else 6)


def test_int8_hexagon_wraps_like_c_and_keeps_period_dividing_6():
    r = np.arange(-128, 128)
    a0, b0 = [g.ravel().astype(np.int8) for g in np.meshgrid(r, r, indexing="ij")]
    st = np.asarray(cy.hex_cycle(7, a0, b0, -1, dtype=jnp.int8))
    assert st.dtype == np.int8
    # the first step agrees with C's wrapping int8 arithmetic (computed in int64 and reduced mod 256)
    a1 = ((a0.astype(np.int64) + b0 + 128) % 256) - 128
    b1 = ((b0.astype(np.int64) - a1 - 1 + 128) % 256) - 128
    np.testing.assert_array_equal(st[1, :, 0], a1)
    np.testing.assert_array_equal(st[1, :, 1], b1)
    np.testing.assert_array_equal(st[6], st[0])  # every one of the 65536 states returns after 6 steps
    back = np.stack([np.all(st[k] == st[0], axis=-1) for k in range(1, 7)])
    period = np.argmax(back, axis=0) + 1
    vals, counts = np.unique(period, return_counts=True)
    assert dict(zip(vals.tolist(), counts.tolist())) == {1: 1, 3: 3, 6: 65532}
    # the 3-cycle is the fixed point (-1, 0) moved by (128, 0), (0, 128), (128, 128): A mod 2 has order 3
    three = {(int(x), int(y)) for x, y in zip(a0[period == 3], b0[period == 3])}
    assert three == {(127, 0), (-1, -128), (127, -128)}


def test_trigger6_states_and_cycle_values():
    st = np.asarray(cy.trigger6(7))
    np.testing.assert_array_equal(st[:6], [[0, 0], [0, -1], [-1, -1], [-2, 0], [-2, 1], [-1, 1]])
    np.testing.assert_array_equal(st[6], st[0])
    vals = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0], [9.0, 10.0], [11.0, 12.0]], np.float32)
    out = np.asarray(cy.cycle_values(vals, 13))
    np.testing.assert_array_equal(out, vals[np.arange(13) % 6])
    with pytest.raises(ValueError, match=r"\(6, \.\.\.\)"):
        cy.cycle_values(np.arange(5), 3)


# ------------------------------------------------------------------ N = 7, 24


def test_gf2_cycle7_table_leads_and_printed_listing():
    a, b, c = 1, 2, 4  # bit i of a state says whether the i-th of (a, b, c) is in the xor
    st = np.asarray(cy.gf2_cycle7(a, b, c, 8))
    np.testing.assert_array_equal(st[:, 0], [1, 3, 5, 4, 7, 2, 6, 1])  # A: a, a^b, a^c, c, a^b^c, b, b^c
    np.testing.assert_array_equal(st[:, 1], [2, 6, 1, 3, 5, 4, 7, 2])
    np.testing.assert_array_equal(st[:, 2], [4, 7, 2, 6, 1, 3, 5, 4])
    for col in range(3):
        assert sorted(st[:7, col]) == list(range(1, 8))  # all 2^3 - 1 non-zero combinations
    A, B, C = (list(st[:7, i]) for i in range(3))
    lead = lambda X, Y, k: all(X[(i + k) % 7] == Y[i] for i in range(7))  # X shows Y's value k steps later
    assert lead(B, A, 2) and lead(C, B, 2) and lead(A, C, 3)
    # the text's four lines have period 3, and its first three lines period 7 in another order
    pr = np.asarray(cy.gf2_cycle7(a, b, c, 4, printed=True))
    np.testing.assert_array_equal(pr[3], pr[0])
    three = py_orbit(lambda a, b, c: (a ^ (c ^ (b ^ a)), b ^ a, c ^ (b ^ a)), (1, 2, 4), 8)
    assert first_return(three) == 7 and [s[0] for s in three[:7]] != list(st[:7, 0])
    # the python model, and the zero state and equal registers (a = b: zeros appear, period still 7)
    np.testing.assert_array_equal(st, np.array(py_orbit(ref_gf2, (a, b, c), 8)))
    np.testing.assert_array_equal(np.asarray(cy.gf2_cycle7(0, 0, 0, 3)), np.zeros((3, 3)))
    eq = np.asarray(cy.gf2_cycle7(5, 5, 9, 8))
    np.testing.assert_array_equal(eq[7], eq[0])
    assert (eq == 0).any()


def test_cycle24_table_triggers_and_ranges():
    st = np.asarray(cy.cycle24(25))
    ref = np.array(py_orbit(ref_cycle24, (4, 3), 25))
    np.testing.assert_array_equal(st, ref)
    assert first_return([tuple(s) for s in st]) == 24
    a, b = st[1:, 0], st[1:, 1]  # the 24 states after each step, as the notes index them
    assert a.min() >= 1 and a.max() <= 15 and b.min() >= 1 and b.max() <= 15 and not (a == b).any()
    np.testing.assert_array_equal(a[12:18], [9, 7, 2, 11, 15, 12])  # the surviving table fragment
    np.testing.assert_array_equal(b[12:18], [2, 5, 7, 12, 3, 15])
    tests = [b == 1, a == 4, b == 7, b == 12]
    assert [int(t.sum()) for t in tests] == [1, 2, 3, 4]
    assert (np.sum(tests, axis=0) <= 1).all()  # never two at once: or-ing gives 1..10-in-24
    gaps = lambda t: sorted(np.diff(np.r_[np.flatnonzero(t), np.flatnonzero(t)[0] + 24]).tolist())
    assert gaps(tests[1]) == [12, 12] and gaps(tests[3]) == [6, 6, 6, 6] and gaps(tests[2]) == [7, 8, 9]


def test_cycle24_from_other_starts_matches_model():
    starts = [(a, b) for a in range(16) for b in range(16)]
    got = np.asarray(cy.cycle24(30, np.array([s[0] for s in starts]), np.array([s[1] for s in starts])))
    for i, s in enumerate(starts):
        np.testing.assert_array_equal(got[:, i], np.array(py_orbit(ref_cycle24, s, 30)))


# ------------------------------------------------------------------ triggers


def test_every_trigger_pattern_against_modulo_mask():
    n = 37
    for N, tests in cy.TRIGGER_TESTS.items():
        pats = set(tests) | {"".join(p) for p in itertools.product("01", repeat=N)}
        for p in sorted(pats):
            want = np.array([p[i % N] == "1" for i in range(n)])
            np.testing.assert_array_equal(np.asarray(cy.trigger(N, p, n)), want, err_msg=f"N={N} {p}")


def test_trigger_bad_inputs():
    with pytest.raises(ValueError, match="N must be 2, 3 or 6"):
        cy.trigger(5, "10000", 4)
    with pytest.raises(ValueError, match="pattern"):
        cy.trigger(3, "1000", 4)
    with pytest.raises(ValueError, match="pattern"):
        cy.trigger(3, "1x0", 4)
    with pytest.raises(ValueError, match="n"):
        cy.hex_cycle(-1)
    with pytest.raises(ValueError, match="integers"):
        cy.xor_cycle3(1.0, 2.0, 3.0, 3)
    with pytest.raises(ValueError, match="sign"):
        cy.shear_matrix(1, 0)


# ------------------------------------------------------------------ theory, jit/vmap


def test_crystallographic_restriction_by_enumeration():
    g, order = cy.finite_orders(3)
    g, order = np.asarray(g), np.asarray(order)
    assert g.shape == (7**4, 2, 2)
    assert set(order[order > 0].tolist()) == {1, 2, 3, 4, 6}
    # exact check of the vectorised scan: every matrix against Python-integer powers
    exact = np.array([cy.matrix_order(m.astype(np.int64)) for m in g])
    np.testing.assert_array_equal(order, exact)
    tr = np.trace(g, axis1=1, axis2=2)
    det = np.round(np.linalg.det(g)).astype(int)
    fin = order > 0
    assert (np.abs(det[fin]) == 1).all() and (np.abs(tr[fin]) <= 2).all()
    # the trace fixes the order for det = +1, non-identity: 2 cos(2 pi / N) in {-1, 0, 1} -> 3, 4, 6
    for t, N in ((-1, 3), (0, 4), (1, 6)):
        assert set(order[fin & (det == 1) & (tr == t)].tolist()) == {N}


def test_jit_scan_agrees_with_python_loop_and_vmap():
    f = jax.vmap(lambda a, b: cy.hex_cycle(12, a, b))
    a0 = jnp.arange(-3, 4)
    out = np.asarray(f(a0, a0[::-1]))
    for i in range(7):
        np.testing.assert_array_equal(out[i], np.array(py_orbit(ref_hex, (int(a0[i]), int(a0[::-1][i])), 12)))


def test_hexagon_without_offset_a_lags_b_by_two_steps():
    st = np.asarray(cy.hex_cycle(12, 5, -2, 0))
    a, b = st[:, 0], st[:, 1]
    np.testing.assert_array_equal(a[2:], b[:-2])  # a shows b's value two steps (120 degrees) later


def test_four_registers_give_15_states_with_a_5_subcycle_and_three_shears_do_not():
    """p. 74: 2^4 - 1 = 15 = (2^2 + 1)(2^2 - 1); a permuting xor program on four registers reaches all 15."""
    regs = range(4)
    pairs = [(x, y) for x in regs for y in regs if x != y]

    def period(prog):
        s0 = (1, 2, 4, 8)
        s = s0
        for k in range(1, 40):
            s = list(s)
            for x, y in prog:
                s[x] ^= s[y]
            s = tuple(s)
            if s == s0:
                return k

    assert 15 not in {period(p) for p in itertools.product(pairs, repeat=3)}
    p15 = [p for p in itertools.product(pairs, repeat=4) if period(p) == 15]
    assert len(p15) == 48
    assert ((0, 1), (1, 2), (2, 3), (3, 0)) in p15  # the cycle by seven's pattern, one register longer
    assert all(period(p * 3) == 5 for p in p15)  # three passes: the 5-cycle inside
    assert 15 == (2**2 + 1) * (2**2 - 1)


def test_concurrent_cycles_resynchronise_after_the_lcm_and_fermat():
    """p. 74: loops of lengths N1, N2 run side by side return together after lcm(N1, N2) steps (the text's 'GCM'),
    and an odd prime p divides 2^(p-1) - 1, not 2^(p-1)."""
    import math

    s3 = [tuple(r) for r in np.asarray(cy.trigger3(50))]
    s7 = [tuple(r) for r in np.asarray(cy.gf2_cycle7(1, 2, 4, 50))]
    s4 = [tuple(r) for r in np.asarray(cy.quarter_turn(1, 2, 50))]
    s6 = [tuple(r) for r in np.asarray(cy.hex_cycle(50))]
    both = lambda u, v: next(k for k in range(1, 50) if u[k] == u[0] and v[k] == v[0])
    assert both(s3, s7) == math.lcm(3, 7) == 21
    assert both(s4, s6) == math.lcm(4, 6) == 12 != 4 * 6
    for p in (11, 13):
        assert (2 ** (p - 1) - 1) % p == 0 and 2 ** (p - 1) % p == 1


# ------------------------------------------------------------------ review additions


def test_bad_inputs_raise_clear_value_errors():
    """Mismatched register shapes, non-integer parameters and out-of-domain starts: ValueError, never a silent
    truncation (0.5 -> 0, 2.5 -> 2) or an internal JAX TypeError."""
    with pytest.raises(ValueError, match="shape"):
        cy.two_cycle(np.arange(3), np.arange(4), 2)
    with pytest.raises(ValueError, match="shape"):
        cy.xor_cycle3(np.arange(3), 1, np.arange(2), 2)
    with pytest.raises(ValueError, match="shape"):
        cy.hex_cycle(2, np.arange(3), np.arange(4))
    with pytest.raises(ValueError, match="integers"):
        cy.shear_orbit(1, 1, 1, 1, 3, c=0.5)
    for bad_m in (2.5, True, "1"):
        with pytest.raises(ValueError, match="m must be"):
            cy.shear_matrix(bad_m)
        with pytest.raises(ValueError, match="m must be"):
            cy.shear_orbit(bad_m, 1, 1, 1, 3)
    with pytest.raises(ValueError, match="integers"):
        cy.cycle24(3, 4.5, 3)
    with pytest.raises(ValueError, match=r"\[0, 15\]"):
        cy.cycle24(3, 4, 20)
    with pytest.raises(ValueError, match=r"\[0, 15\]"):
        cy.cycle24(3, -1, 3)
    with pytest.raises(ValueError, match="max_order"):
        cy.matrix_order(np.eye(2, dtype=int), -1)
    with pytest.raises(ValueError, match="max_order"):
        cy.finite_orders(2, 2.5)


def test_offsets_broadcast_with_the_registers():
    """A batch of offsets c runs with scalar starts (was: a scan carry-type error)."""
    c = np.array([-1, 0, 3])
    got = np.asarray(cy.hex_cycle(7, 1, 1, c))
    for i, ci in enumerate(c):
        np.testing.assert_array_equal(got[:, i], np.array(py_orbit(lambda a, b: ref_hex(a, b, ci), (1, 1), 7)))
    got = np.asarray(cy.shear_orbit(1, 1, 2, -1, 7, c=c))
    assert got.shape == (7, 3, 2) and (got[6] == got[0]).all()


def test_under_jit_registers_may_be_traced():
    f = jax.jit(lambda v1, v2, c: (cy.two_cycle(v1, v2, 4), cy.hex_cycle(7, 1, 1, c), cy.cycle24(25, v1, v2)))
    two, hexa, c24 = f(4, 3, -1)
    np.testing.assert_array_equal(two, [4, 3, 4, 3])
    np.testing.assert_array_equal(np.asarray(hexa)[:6, 0], [1, 2, 0, -3, -4, -2])
    np.testing.assert_array_equal(np.asarray(c24), np.array(py_orbit(ref_cycle24, (4, 3), 25)))


def test_offset_hexagon_positivity_condition_p72():
    """p. 72: 'with a > 0, b > 0 and 2c > a + b the sequence in a is always positive', for the offset form
    a := a + b; b := b - a + c (the one that is Eq. (6.2) at c = -1). False as printed (a = 1, b = 2, c = 2 reaches
    a = 0; (1, 12, 7) reaches -5); with a, b > 0 it holds exactly when also b < c."""
    grid = np.array(list(itertools.product(range(1, 13), range(1, 13), range(-12, 13))))
    a0, b0, c = grid.T
    a = np.asarray(cy.hex_cycle(6, a0, b0, c))[:, :, 0]  # (6, K): the sequence in register a
    positive = (a > 0).all(axis=0)
    printed = 2 * c > a0 + b0
    assert (printed & ~positive).sum() > 0  # counterexamples to the printed condition
    np.testing.assert_array_equal(positive, printed & (b0 < c))  # the corrected condition, exactly
    i = np.flatnonzero((a0 == 1) & (b0 == 12) & (c == 7))[0]
    assert a[:, i].min() == -5 and a[:, np.flatnonzero((a0 == 1) & (b0 == 2) & (c == 2))[0]].min() == 0
    # the closed form behind it: a runs a, a + b, c + b, 2c - a, 2c - a - b, c - b
    np.testing.assert_array_equal(a, np.stack([a0, a0 + b0, c + b0, 2 * c - a0, 2 * c - a0 - b0, c - b0]))


def test_xor_swaps_and_the_two_line_code_p68_69():
    """(3.1): xor-swapping (1, 2) then (2, 3) rotates three registers in six instructions; the brigade needs a
    fourth register and four moves. p. 69: three passes of the two-line code r1 ^= r2; r2 ^= r1 equal two passes
    of the three-line xor swap (the identity, six xors), and r1 runs r1, r1 ^ r2, r2."""
    rng = np.random.default_rng(1)
    r = [int(x) for x in rng.integers(0, 2**31, 3)]

    def swap(s, i, j):
        s[i] ^= s[j]
        s[j] ^= s[i]
        s[i] ^= s[j]

    s = list(r)
    swap(s, 0, 1)
    swap(s, 1, 2)
    assert s == [r[1], r[2], r[0]]  # a cyclic shift of [a, b, c]
    two_line = lambda x, y: (x ^ y, y ^ x ^ y)
    x, y = r[0], r[1]
    seq = []
    for _ in range(3):
        seq.append(x)
        x, y = two_line(x, y)
    assert (x, y) == (r[0], r[1]) and seq == [r[0], r[0] ^ r[1], r[1]]
    s = r[:2]
    swap(s, 0, 1)
    swap(s, 0, 1)
    assert s == r[:2]
    # the module's trigger3 is this two-line code
    st = np.asarray(cy.trigger3(4))
    assert [tuple(v) for v in st] == [(0, 1), two_line(0, 1), two_line(*two_line(0, 1)), (0, 1)]


def test_three_register_shear_programs_find_no_new_period_p71():
    """p. 71: the search of three-instruction, three-register shear programs with small multipliers found no new
    N. Every program r_i += k r_j (k in +-1, +-2, i != j), three instructions: each is periodic with N in
    {1, 2, 3, 4, 6} or of infinite order (exact int64 powers, entries stay small for finite orders)."""
    ops = []
    for i, j in itertools.permutations(range(3), 2):
        for k in (-2, -1, 1, 2):
            E = np.eye(3, dtype=np.int64)
            E[i, j] = k
            ops.append(E)
    ops = np.array(ops)
    idx = np.array(list(itertools.product(range(len(ops)), repeat=3)))
    M = ops[idx[:, 2]] @ ops[idx[:, 1]] @ ops[idx[:, 0]]  # (13824, 3, 3): one loop pass
    P = M.copy()
    order = np.zeros(len(M), int)
    for k in range(1, 25):
        hit = (P == np.eye(3, dtype=np.int64)).all(axis=(1, 2)) & (order == 0)
        order[hit] = k
        P = P @ M
        P[np.abs(P).max(axis=(1, 2)) > 2**20] = 0  # escaped: exact until here, and 0 @ M never becomes I
    found = set(order[order > 0].tolist())
    assert {3, 4, 6} <= found <= {1, 2, 3, 4, 6}  # 1: programs that undo themselves
    # and the trace decides it, as for two registers: trace 3 +- (1, 2, 3) for orders 6, 4, 3 (eigenvalue 1 kept)
    tr = np.trace(M, axis1=1, axis2=2)
    for N, t in ((3, 0), (4, 1), (6, 2)):
        assert set(tr[order == N].tolist()) == {t}


def test_one_inequality_cuts_only_runs_of_adjacent_states_p72():
    """p. 72: 2-in-6 and 3-in-6 triggers with non-adjacent phases cannot be made by turning the equality test
    into an inequality: the six states are the vertices of a convex hexagon, and a half-plane w . t > g takes a
    run of consecutive vertices. Brute force over integer w in [-4, 4]^2 and all thresholds."""
    st = np.asarray(cy.trigger6(6))
    cuts = set()
    for w in itertools.product(range(-4, 5), repeat=2):
        v = st @ np.array(w)
        for g in np.arange(-20, 21) + 0.5:
            cuts.add("".join("1" if x > g else "0" for x in v))
    runs = {p for p in map("".join, itertools.product("01", repeat=6)) if (p + p[0]).count("01") <= 1}
    assert cuts == runs and len(runs) == 32  # empty, full, and the 30 cyclic runs
    assert "101000" not in cuts and "110100" not in cuts and "100100" not in cuts and "110000" in cuts
    # which is why the companion code's tests for those use two comparisons or an equality
    for p in ("101000", "110100", "100100"):
        np.testing.assert_array_equal(np.asarray(cy.trigger(6, p, 12)), [p[i % 6] == "1" for i in range(12)])
