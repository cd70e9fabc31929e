"""Two-plane black/white/transparent bitmaps and their Porter-Duff algebra (GG III, I.7; gems.image.bitcomp)."""

import itertools
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gems.image import bitcomp as bc

VALID = [(0, 0), (1, 0), (1, 1)]  # transparent, black, white
PAIRS = np.array([(a, b, c, d) for a, b in VALID for c, d in VALID], bool)  # all 9 defined pixel pairs
RNG = np.random.default_rng(11)


def _random_planes(shape, rng=RNG):
    v = rng.integers(-1, 2, shape)
    return tuple(np.asarray(p) for p in bc.encode(v))


def _fraction_porter_duff(op, p, q):
    """Premultiplied Porter-Duff in exact rationals, written from the 1984 table (not from the module)."""
    (ap, cp), (aq, cq) = p, q
    one, zero = Fraction(1), Fraction(0)
    fp, fq = {
        "clear": (zero, zero), "P": (one, zero), "Q": (zero, one),
        "P over Q": (one, 1 - ap), "Q over P": (1 - aq, one),
        "P in Q": (aq, zero), "Q in P": (zero, ap), "P out Q": (1 - aq, zero), "Q out P": (zero, 1 - ap),
        "P atop Q": (aq, 1 - ap), "Q atop P": (1 - aq, ap), "P xor Q": (1 - aq, 1 - ap),
    }[op]  # fmt: skip
    return fp * ap + fq * aq, fp * cp + fq * cq


def test_twelve_operators_equal_premultiplied_porter_duff_exhaustively():
    assert len(bc.OPERATORS) == 12
    for op in bc.OPERATORS:
        ra, rb = bc.composite(op, (PAIRS[:, 0], PAIRS[:, 1]), (PAIRS[:, 2], PAIRS[:, 3]))
        ra, rb = np.asarray(ra), np.asarray(rb)
        for i, (pa, pb, qa, qb) in enumerate(PAIRS):
            a, c = _fraction_porter_duff(op, (Fraction(int(pa)), Fraction(int(pb))), (Fraction(int(qa)), Fraction(int(qb))))
            assert (a, c) == (int(ra[i]), int(rb[i])), (op, PAIRS[i])
        assert bool(np.all(np.asarray(bc.is_valid(ra, rb)))), f"{op} produced an undefined pixel"
        # and the float reference of the module agrees
        fa, fc = bc.porter_duff(op, bc.to_float(PAIRS[:, 0], PAIRS[:, 1]), bc.to_float(PAIRS[:, 2], PAIRS[:, 3]))
        np.testing.assert_array_equal(np.asarray(fa), ra.astype(np.float32))
        np.testing.assert_array_equal(np.asarray(fc), rb.astype(np.float32))


def test_table_1_formulas_as_printed():
    pa, pb, qa, qb = (PAIRS[:, i] for i in range(4))
    printed = {  # the gem's Table 1, AND = *, OR = +, XOR = ^
        "clear": (0 * pa, 0 * pa), "P": (pa, pb), "Q": (qa, qb),
        "P over Q": (pa | qa, pb | (~pa & qb)), "P in Q": (pa & qa, qa & pb), "P out Q": (pa & ~qa, ~qa & pb),
        "P atop Q": (qa, (qa & pb) | (~pa & qb)), "P xor Q": (pa ^ qa, (~qa & pb) | (~pa & qb)),
    }  # fmt: skip
    for op, (a, b) in printed.items():
        ra, rb = bc.composite(op, (pa, pb), (qa, qb))
        np.testing.assert_array_equal(np.asarray(ra), a.astype(bool))
        np.testing.assert_array_equal(np.asarray(rb), b.astype(bool))
    # and the descriptions: atop = (P in Q) u (Q out P), xor = (P out Q) u (Q out P), as unions of disjoint pieces
    for op, (x, y) in {"P atop Q": ("P in Q", "Q out P"), "P xor Q": ("P out Q", "Q out P")}.items():
        r = [np.asarray(t) for t in bc.composite(op, (pa, pb), (qa, qb))]
        u, v = ([np.asarray(t) for t in bc.composite(o, (pa, pb), (qa, qb))] for o in (x, y))
        assert not np.any(u[0] & v[0])
        np.testing.assert_array_equal(r[0], u[0] | v[0])
        np.testing.assert_array_equal(r[1], u[1] | v[1])


@pytest.mark.parametrize("dtype", [jnp.uint8, jnp.uint32])
def test_packed_words_equal_the_pixelwise_result(dtype):
    (pa, pb), (qa, qb) = _random_planes((6, 77)), _random_planes((6, 77))
    from gems.image import bitpack as bp

    pk = lambda x: bp.pack_bits(x, dtype)
    for op in bc.OPERATORS:
        ra, rb = bc.composite(op, (pk(pa), pk(pb)), (pk(qa), pk(qb)))
        ua, ub = bc.composite(op, (pa, pb), (qa, qb))
        assert ra.dtype == dtype
        np.testing.assert_array_equal(np.asarray(bp.unpack_bits(ra)), np.asarray(bp.unpack_bits(pk(ua))))
        np.testing.assert_array_equal(np.asarray(bp.unpack_bits(rb)), np.asarray(bp.unpack_bits(pk(ub))))
        if dtype == jnp.uint8:  # and against numpy.packbits of the pixelwise result, padding bits zero
            np.testing.assert_array_equal(np.asarray(ra), np.packbits(np.asarray(ua), axis=-1))


def test_algebra_on_random_bitmaps():
    P, Q, S = (_random_planes((4, 40)) for _ in range(3))
    c = lambda op, x, y: tuple(np.asarray(t) for t in bc.composite(op, x, y))
    clear = c("clear", P, P)
    for op in ("P over Q", "P in Q"):  # associative
        np.testing.assert_array_equal(c(op, c(op, P, Q), S), c(op, P, c(op, Q, S)))
    # xor is associative in coverage only: where all three are opaque, (P xor Q) xor S shows S, P xor (Q xor S) shows P
    left, right = c("P xor Q", c("P xor Q", P, Q), S), c("P xor Q", P, c("P xor Q", Q, S))
    np.testing.assert_array_equal(left[0], right[0])
    all3 = P[0] & Q[0] & S[0]
    np.testing.assert_array_equal(left[1][all3], S[1][all3])
    np.testing.assert_array_equal(right[1][all3], P[1][all3])
    np.testing.assert_array_equal(left[1][~all3], right[1][~all3])
    np.testing.assert_array_equal(c("P over Q", P, clear), P)
    np.testing.assert_array_equal(c("P over Q", clear, P), P)
    # in and out split P: their coverages partition P's, and together they give P back
    i, o = c("P in Q", P, Q), c("P out Q", P, Q)
    assert not np.any(i[0] & o[0])
    np.testing.assert_array_equal(i[0] | o[0], P[0])
    np.testing.assert_array_equal(i[1] | o[1], P[1])
    # P in Q and Q in P agree in alpha only
    np.testing.assert_array_equal(c("P in Q", P, Q)[0], c("Q in P", P, Q)[0])
    assert not np.array_equal(c("P in Q", P, Q)[1], c("Q in P", P, Q)[1])
    # the mirrored operators are the originals with the arguments exchanged; A/B spellings are aliases
    for op in ("over", "in", "out", "atop"):
        np.testing.assert_array_equal(c(f"Q {op} P", P, Q), c(f"P {op} Q", Q, P))
    np.testing.assert_array_equal(c("A over B", P, Q), c("P over Q", P, Q))


def test_every_program_computes_its_operator_and_none_is_longer_than_needed():
    pa, pb, qa, qb = (PAIRS[:, i] for i in range(4))
    for op, prog in bc.PROGRAMS.items():
        r = bc.run_bitblts(prog, (pa, pb), (qa, qb))
        t = bc.composite(op, (pa, pb), (qa, qb))
        for x, y in zip(r, t):
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    best = bc.search_bitblts(3, True)
    counts = {op: None if p is None else len(p) for op, p in best.items()}
    assert counts == {"clear": 2, "P": 2, "Q": 0, "P over Q": 3, "Q over P": None, "P in Q": 3, "Q in P": 2,
                      "P out Q": 3, "Q out P": 2, "P atop Q": 3, "Q atop P": None, "P xor Q": 3}  # fmt: skip
    for op, prog in best.items():  # the search's own programs are right too
        if prog is not None:
            for x, y in zip(bc.run_bitblts(prog, (pa, pb), (qa, qb)), bc.composite(op, (pa, pb), (qa, qb))):
                np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
        assert len(bc.PROGRAMS[op]) == (4 if prog is None else len(prog))  # PROGRAMS is minimal


def test_with_eight_transfer_modes_p_out_q_needs_four_blts():
    # a bitblt with the eight QuickDraw-style transfer modes (none negates the destination): the gem's own
    # table then needs four bitblts for P out Q, so "two to four" fits this machine model
    pa, pb, qa, qb = (PAIRS[:, i] for i in range(4))
    best = bc.search_bitblts(4, True, bc.TRANSFER_MODES)
    counts = {op: None if p is None else len(p) for op, p in best.items()}
    assert counts == {"clear": 2, "P": 2, "Q": 0, "P over Q": 3, "Q over P": 4, "P in Q": 3, "Q in P": 2,
                      "P out Q": 4, "Q out P": 2, "P atop Q": 3, "Q atop P": 4, "P xor Q": 3}  # fmt: skip
    for op, prog in best.items():
        assert all(r in bc.TRANSFER_MODES for _, r, _ in prog)
        for x, y in zip(bc.run_bitblts(prog, (pa, pb), (qa, qb)), bc.composite(op, (pa, pb), (qa, qb))):
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    with pytest.raises(ValueError, match="rops"):
        bc.search_bitblts(3, True, (16,))


def test_without_beta_le_alpha_three_blts_no_longer_suffice_for_atop_and_xor():
    best = bc.search_bitblts(3, False)  # all 16 bit combinations, undefined pixels included
    assert {op for op, p in best.items() if p is None} == {"Q over P", "P atop Q", "Q atop P", "P xor Q"}
    vals = list(itertools.product((0, 1), repeat=4))
    A = np.array(vals, bool)
    # the programs that use beta <= alpha are wrong on undefined pixels
    r = bc.run_bitblts(bc.PROGRAMS["P xor Q"], (A[:, 0], A[:, 1]), (A[:, 2], A[:, 3]))
    pa, pb, qa, qb = A.T
    assert not np.array_equal(np.asarray(r[1]), (~qa & pb) | (~pa & qb))


def test_encode_decode_round_trip_and_validity():
    img = np.array([[-1, 0, 1], [1, 0, -1]])
    a, b = bc.encode(img)
    np.testing.assert_array_equal(np.asarray(a), img >= 0)
    np.testing.assert_array_equal(np.asarray(decode := bc.decode(a, b)), img)
    assert decode.dtype == jnp.int8
    assert int(bc.decode(np.array(False), np.array(True))) == 2
    np.testing.assert_array_equal(np.asarray(bc.is_valid(PAIRS[:, 0], PAIRS[:, 1])), True)
    assert not bool(bc.is_valid(np.array(False), np.array(True)))
    assert not bool(bc.is_valid(np.uint8(0b1111_0000), np.uint8(0b0000_1000)))


def test_jit_and_vmap_and_edge_cases():
    P, Q = _random_planes((3, 8, 16)), _random_planes((3, 8, 16))
    f = jax.jit(lambda pa, pb, qa, qb: bc.composite("P atop Q", (pa, pb), (qa, qb)))
    batched = jax.vmap(f)(*P, *Q)
    for i in range(3):
        r = bc.composite("P atop Q", (P[0][i], P[1][i]), (Q[0][i], Q[1][i]))
        np.testing.assert_array_equal(np.asarray(batched[1][i]), np.asarray(r[1]))
    z = np.zeros((4, 4), bool)
    o = np.ones((4, 4), bool)
    for op in bc.OPERATORS:  # all-transparent and all-opaque inputs
        ra, rb = bc.composite(op, (z, z), (o, o))
        fa, fb = bc.porter_duff(op, (0.0 * z, 0.0 * z), (1.0 * o, 1.0 * o))
        np.testing.assert_array_equal(np.asarray(ra), np.asarray(fa) == 1)
    # broadcasting a single pixel against a bitmap
    ra, _ = bc.composite("P over Q", (np.array(True), np.array(False)), (z, z))
    assert ra.shape == (4, 4) and bool(np.all(np.asarray(ra)))


def test_bad_input():
    z = np.zeros((4, 4), bool)
    with pytest.raises(ValueError, match="undefined"):
        bc.composite("P over Q", (z, ~z), (z, z))
    with pytest.raises(ValueError, match="op must be"):
        bc.composite("P under Q", (z, z), (z, z))
    with pytest.raises(ValueError, match="broadcast"):
        bc.composite("P over Q", (z, z), (np.zeros((3, 3), bool),) * 2)
    with pytest.raises(ValueError, match="same dtype"):
        bc.composite("P over Q", (z, z), (np.zeros((4, 4), np.uint8),) * 2)
    with pytest.raises(ValueError, match="share shape and dtype"):
        bc.composite("P over Q", (z, np.zeros((4, 4), np.uint8)), (z, z))
    with pytest.raises(ValueError, match="uint8, uint16 or uint32"):
        bc.composite("P over Q", (np.zeros(3, np.int32),) * 2, (np.zeros(3, np.int32),) * 2)
    with pytest.raises(ValueError, match="pair"):
        bc.composite("P over Q", z, (z, z))
    with pytest.raises(ValueError, match="only -1"):
        bc.encode([0, 2])
    with pytest.raises(ValueError, match="bad bitblt"):
        bc.run_bitblts((("Pa", 12, "Qa"),), (z, z), (z, z))
