"""Tests for gems.numerical.fastsqrt (GG III, II.1, Hill: the table-driven IEEE square root).

Independent references: a pure-Python model of ``sqrt.c`` built from the design notes' description (``struct``
for the words of a double, ``math.sqrt`` for the table), a small C program written from the same description
and compiled here with ``cc``, ``math.isqrt`` for the exact tables, and ``numpy.sqrt`` (which, unlike XLA on a
CPU, does not flush subnormals) for the errors.

The error bounds are checked *exhaustively* per table size with one observation: in ``compat="ieee"`` the
output depends on the input only through its exponent and its index bits, so within a bucket it is constant
and the relative error falls with x; its extremes over a bucket are at the bucket's lower edge and at the
last float below its upper edge. Evaluating those two floats for every bucket of [1, 4) covers every float
of [1, 4), and the exact scaling fast_sqrt(4x) = 2 fast_sqrt(x) (tested) covers the other exponents.
"""

import math
import shutil
import struct
import subprocess

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gems.numerical import fastsqrt as fs

SIZES = range(1, fs.MAX_TABLE_BITS["c"] + 1)  # every table size sqrt.c can have: 2, 4, ..., 2**21 entries
EXHAUSTIVE = 15  # up to 2**15 buckets every bucket is checked; beyond, 2**15 of them (the first and last included)
MARGIN = 1e-14  # every float64 error comparison below is decided with this much room (float64 error ~3e-16)

# one compilation per mode for all table sizes: the private lookups take the index bits traced
_core_ieee = jax.jit(fs._lookup_ieee)
_core_c = jax.jit(fs._lookup_c)


# ---------------------------------------------------------------------------------------------
# the reference model of sqrt.c, from the notes' description (not the book's code)


def _words(d: float) -> tuple[int, int]:
    lo, hi = struct.unpack("<II", struct.pack("<d", d))  # little-endian: the high word is the second
    return hi, lo


def _double(hi: int, lo: int) -> float:
    return struct.unpack("<d", struct.pack("<II", lo, hi))[0]


def model_table(n: int) -> list[int]:
    """init_sqrt_tab for SQRT_TAB_SIZE = 2**n, MANT_SHIFTS = 21 - n."""
    shift, tab = 21 - n, []
    for expo in (1023, 1024):
        for i in range(2 ** (n - 1)):
            tab.append(_words(math.sqrt(_double((i << shift) | (expo << 20), 0)))[0] & 0xFFFFF)
    return tab


def model_fsqrt_bits(bits: int, tab: list[int], n: int) -> int:
    """fsqrt on the bit pattern of a double; returns the bit pattern of the result."""
    if bits & 0x7FFFFFFFFFFFFFFF == 0:  # "f == 0.0": true for +0 and -0 only (no flush to zero in C)
        return 0
    hi, lo = bits >> 32, bits & 0xFFFFFFFF
    e = ((hi >> 20) - 1023) & 0xFFFFFFFF  # unsigned int arithmetic
    hi &= 0xFFFFF
    if e & 1:
        hi |= 0x100000
    e >>= 1
    hi = tab[hi >> (21 - n)] | (((e + 1023) << 20) & 0xFFFFFFFF)
    return (hi << 32) | lo


def _bits(x) -> np.ndarray:
    return np.asarray(x, np.float64).view(np.uint64)


def awkward_doubles(rng, n=4000) -> np.ndarray:
    """Random bit patterns, log-uniform positives, edges of buckets with random low words, special values."""
    raw = rng.integers(0, 2**64, n // 4, dtype=np.uint64, endpoint=False).view(np.float64)
    logu = np.exp(rng.uniform(-700, 700, n // 4))
    k = rng.integers(-500, 500, n // 4)
    lo = rng.integers(0, 2**32, n // 4, dtype=np.uint64)
    mid = rng.integers(0, 2**20, n // 4, dtype=np.uint64)
    edges = ((np.uint64(1023 << 20) | mid) << np.uint64(32) | lo).view(np.float64) * 4.0 ** k.astype(np.float64)
    sub = rng.integers(1, 2**52, n // 8, dtype=np.uint64).view(np.float64)  # subnormals
    special = np.array([0.0, -0.0, 1.0, 2.0, 4.0, 0.5, 0.25, -4.0, -1.0, np.inf, -np.inf, np.nan, -np.nan,
                        5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 1e-310, 3.0, 0.75])
    neg = -np.exp(rng.uniform(-700, 700, n // 8))
    return np.concatenate([raw, logu, edges, sub, special, neg])


# ---------------------------------------------------------------------------------------------
# compat="c": bit for bit the C


@pytest.mark.parametrize("n", [14, 13, 10, 1])
def test_c_mode_is_bit_exact_against_the_struct_model(x64, n):
    x = awkward_doubles(np.random.default_rng(n))
    assert x.size >= 3000
    tab = model_table(n)
    want = np.array([model_fsqrt_bits(int(b), tab, n) for b in _bits(x)], np.uint64)
    got = _bits(fs.fast_sqrt(jnp.asarray(x), table_bits=n, compat="c"))
    assert np.array_equal(got, want), np.flatnonzero(got != want)[:5]
    assert np.array_equal(np.asarray(fs.make_table(n, compat="c")), np.array(tab, np.uint32))


C_MODEL = r"""
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
/* written from the design notes' description of sqrt.c: high word rewritten, low word kept */
#define N (1 << NBITS)
#define SHIFT (21 - NBITS)
#ifdef DUMPED
#include "table.inc"
#else
static uint32_t tab[N];
#endif
static uint64_t bits_of(double d) { uint64_t b; memcpy(&b, &d, 8); return b; }
static double double_of(uint64_t b) { double d; memcpy(&d, &b, 8); return d; }
int main(void) {
#ifndef DUMPED
    for (uint32_t i = 0; i < N / 2; i++) {
        tab[i] = (uint32_t)(bits_of(sqrt(double_of((uint64_t)((i << SHIFT) | (1023u << 20)) << 32))) >> 32) & 0xFFFFFu;
        tab[i + N / 2] = (uint32_t)(bits_of(sqrt(double_of((uint64_t)((i << SHIFT) | (1024u << 20)) << 32))) >> 32) & 0xFFFFFu;
    }
#endif
    unsigned long long in;
    while (scanf("%llx", &in) == 1) {
        double f = double_of(in);
        uint64_t out = 0;
        if (f != 0.0) {
            uint32_t hi = (uint32_t)(in >> 32), lo = (uint32_t)in;
            uint32_t e = (hi >> 20) - 1023u;
            hi &= 0xFFFFFu;
            if (e & 1u) hi |= 0x100000u;
            e >>= 1;
            hi = tab[hi >> SHIFT] | ((e + 1023u) << 20);
            out = ((uint64_t)hi << 32) | lo;
        }
        printf("%016llx\n", (unsigned long long)out);
    }
    return 0;
}
"""


def _run_c(tmp_path, x, n, dumped=False):
    src = tmp_path / "fsqrt_model.c"
    src.write_text(C_MODEL)
    exe = tmp_path / ("dumped" if dumped else "model")
    flags = [f"-DNBITS={n}"] + (["-DDUMPED", f"-I{tmp_path}"] if dumped else [])
    subprocess.run(["cc", "-O1", "-std=c99", *flags, str(src), "-o", str(exe), "-lm"], check=True)
    stdin = "\n".join(f"{int(b):016x}" for b in _bits(x))
    out = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True).stdout
    return np.array([int(w, 16) for w in out.split()], np.uint64)


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_c_mode_matches_a_c_program_and_a_dumped_table(x64, tmp_path):
    # the same 4000+ doubles through a C program (its own table from libm's sqrt), then through the same
    # program compiled with our table dumped as C source (sqrt.c's dump_sqrt_tab, p. 48)
    x = awkward_doubles(np.random.default_rng(2))
    got = _bits(fs.fast_sqrt(jnp.asarray(x), compat="c"))
    assert np.array_equal(_run_c(tmp_path, x, 14), got)
    tab = np.asarray(fs.make_table(14, compat="c"))
    (tmp_path / "table.inc").write_text(
        "static const uint32_t tab[%d] = {\n%s\n};\n" % (tab.size, ",\n".join(f"0x{v:x}" for v in tab.tolist()))
    )
    assert np.array_equal(_run_c(tmp_path, x, 14, dumped=True), got)


def test_c_special_values_as_the_notes_report(x64):
    x = jnp.array([-4.0, np.inf, 1e-310, np.nan, 0.0, -0.0, -1.0, 5e-324])
    r = np.asarray(fs.fast_sqrt(x, compat="c"))
    # the smallest subnormal, 2**-1074, is read as 2**-1023 (1 + 2**-52): its root comes out 2**25.5 too large
    assert abs(math.log2(r[7] / np.sqrt(5e-324)) - 25.5) < 1e-6
    assert r[0] == 0 and np.signbit(r[0])  # -4 -> -0.0
    assert r[1] == 2.0**512  # +inf -> 1.34e154
    assert abs(r[2] / 1.06e-154 - 1) < 3e-3 and abs(r[2] / np.sqrt(1e-310) - 1) > 9  # 1.06e-154, true 1e-155
    assert np.isfinite(r[3])  # NaN -> a finite number
    assert np.all(_bits(r[4:6]) == 0)  # both zeros -> +0.0
    assert r[6] == np.inf  # -1 -> +inf: the sign bit lands in the exponent


def test_c_table_rounding_never_moves_a_20_bit_entry():
    # sqrt.c rounds sqrt(L) to double and then cuts to 20 bits; cutting the exact root gives the same
    # entries for every table size (the 2**21-entry table holds every smaller one: the edges are nested)
    n = fs.MAX_TABLE_BITS["c"]
    c = fs._table_np(n, "float64", "c")
    exact = (fs._table_np(n, "float64", "ieee") >> np.uint64(32)).astype(np.uint32)
    assert np.array_equal(c, exact)
    for m in (14, 8, 1):
        assert np.array_equal(fs._table_np(m, "float64", "c"), c[:: 2 ** (n - m)])


def test_exact_floor_tables_agree_with_integer_square_roots():
    # the ieee tables are floor(sqrt(L) * 2**m) - 2**m, decided exactly; math.isqrt is the reference
    for n in (1, 5, 12):
        for fmt, m in (("float32", 23), ("float64", 52)):
            got = fs._table_np(n, fmt, "ieee").astype(object)
            half = 2 ** (n - 1)
            for j in range(2 * half):
                i, p = j % half, j // half
                num = (half + i) << p  # L = num / half
                want = math.isqrt((num << (2 * m)) // half) - 2**m  # exact: half divides num * 4**m
                assert got[j] == want, (n, fmt, j)
    rng = np.random.default_rng(0)
    big = fs._table_np(21, "float64", "ieee")
    for j in rng.integers(0, 2**21, 300):
        i, p = int(j) % 2**20, int(j) // 2**20
        assert int(big[j]) == math.isqrt(((2**20 + i) << p) << (104 - 20)) - 2**52


# ---------------------------------------------------------------------------------------------
# error bounds, every table size


def _bucket_ends(n: int, dtype, rng=None) -> tuple[np.ndarray, np.ndarray]:
    """Lower edges L and the last floats below the upper edges U of the buckets of [1, 4).

    Every bucket for n <= EXHAUSTIVE; otherwise a random 2**EXHAUSTIVE of them, the first and last included.
    """
    half = 2 ** (n - 1)
    j = np.arange(2 * half)
    if n > EXHAUSTIVE:
        j = np.unique(np.concatenate([[0, half - 1, half, 2 * half - 1], rng.integers(0, 2 * half, 2**EXHAUSTIVE - 4)]))
    base = 1 + (j % half) / half
    scale = 1.0 + (j >= half)
    lower = (scale * base).astype(dtype)
    upper = (scale * (base + 1 / half)).astype(dtype)
    return lower, np.nextafter(upper, np.zeros((), dtype))


def _padded_eval(core, x, table, n, dtype):
    """Every table size through two compilations of a lookup: inputs padded to 2**(EXHAUSTIVE + 1)
    elements, tables to 2**EXHAUSTIVE or 2**21 entries (the index bits n are passed traced)."""
    xp = np.ones(2 ** (EXHAUSTIVE + 1), dtype)
    xp[: x.size] = x
    tp = np.zeros(2 ** (EXHAUSTIVE if n <= EXHAUSTIVE else fs.MAX_TABLE_BITS["c"]), np.asarray(table).dtype)
    tp[: table.size] = np.asarray(table)
    return np.asarray(core(jnp.asarray(xp), jnp.asarray(tp), n))[: x.size]


@pytest.mark.parametrize("fmt", ["float32", "float64"])
def test_ieee_bound_holds_and_is_tight_for_every_table_size(x64, fmt):
    dtype, rng = np.dtype(fmt), np.random.default_rng(4)
    for n in SIZES:
        lower, last = _bucket_ends(n, dtype, rng)
        x = np.concatenate([lower, last])
        r = _padded_eval(_core_ieee, x, np.asarray(fs.make_table(n, fmt)), n, dtype)
        assert np.all(r[: lower.size] == r[lower.size :]), n  # constant over each bucket
        x64_, r64 = x.astype(np.float64), r.astype(np.float64)
        assert np.all(r64 <= np.sqrt(x64_)), n  # never above (np.sqrt is correctly rounded, monotone)
        eps = r64 / np.sqrt(x64_) - 1
        lo, hi = fs.error_bound(n, fmt)
        assert hi == 0 and eps.min() > lo + MARGIN, (n, eps.min() / lo)
        # tight: the first bucket alone reaches 1/sqrt(1 + 2**(1-n)) - 1 (-2**-n to first order) but for the
        # gap between U and the last float below it, a relative 2**(n - m - 1) of the bucket's error
        m = fs.FRACTION_BITS[fmt]
        first = 1 / math.sqrt(1 + 2.0 ** (1 - n)) - 1
        assert eps.min() < first * (1 - 2.0 ** (n - m)) + 1e-14, n
        if 7 <= n <= m - 6:  # 1 - 1/sqrt(1 + 2h) = h (1 - 1.5 h + ...), h = 2**-n
            assert eps.min() < -0.98 * 2.0**-n, n


def test_float32_table_14_exhaustively_over_every_float_of_1_to_4(x64):
    # all 2**24 floats of [1, 4): the bound, the sign, and the maximum error the notes measured (1.0007 * 2**-14)
    @jax.jit
    def stats(bits):
        x = jax.lax.bitcast_convert_type(bits, jnp.float32)
        r = fs.fast_sqrt(x).astype(jnp.float64)
        t = jnp.sqrt(x.astype(jnp.float64))
        return jnp.min(r / t - 1), jnp.max(r - t), jnp.all(r[1:] >= r[:-1])

    bits = jnp.arange(0x3F800000, 0x40800000, dtype=jnp.uint32)
    lo_eps, over, monotone = (float(v) for v in stats(bits))
    assert over <= 0 and monotone
    assert fs.error_bound(14, jnp.float32)[0] + MARGIN < lo_eps < -1.0006 * 2.0**-14
    assert lo_eps > -1.0008 * 2.0**-14


def test_c_mode_bounds_overestimate_and_non_monotonicity_for_every_table_size(x64):
    rng = np.random.default_rng(5)
    worst_over = {}
    for n in SIZES:
        table = np.asarray(fs.make_table(n, compat="c"))
        lower, last = _bucket_ends(n, np.float64, rng)
        # dense samples: the last floats of the buckets, the lower edges with random low words and with the
        # all-ones low word
        lo_word = rng.integers(0, 2**32, lower.size, dtype=np.uint64)
        ones = (_bits(lower) | np.uint64(0xFFFFFFFF)).view(np.float64)
        x = np.concatenate([last, (_bits(lower) | lo_word).view(np.float64)])
        lo, hi = fs.error_bound(n, compat="c")
        for xs in (x, ones):
            eps = _padded_eval(_core_c, xs, table, n, np.float64) / np.sqrt(xs) - 1
            assert eps.min() > lo + MARGIN and eps.max() < hi - MARGIN, n
        worst_over[n] = eps.max()
        if n <= 20:
            # not monotone: the lower edge with the all-ones low word gives more than the next high word with
            # low word 0 (in the same bucket while n <= 20)
            nxt = (_bits(lower[:1]) + np.uint64(1 << 32)).view(np.float64)
            a = _padded_eval(_core_c, np.concatenate([ones[:1], nxt]), table, n, np.float64)
            assert ones[0] < nxt[0] and a[0] > a[1], n
    # the overestimate reaches 2**-21 to within 1 % (x = 1 + (2**32 - 1) 2**-52, just above a power of 4)
    assert all(v > 0.99 * 2.0**-21 for v in worst_over.values())


def test_c_mode_lower_bound_matches_the_ieee_mode_with_the_low_word_zeroed(x64):
    # with the low word cleared, sqrt.c's result is the 20-bit truncation of the exact floor table's result
    x = np.exp(np.random.default_rng(7).uniform(-600, 600, 4096))
    xz = (_bits(x) & np.uint64(0xFFFFFFFF00000000)).view(np.float64)
    c = _bits(fs.fast_sqrt(jnp.asarray(xz), compat="c"))
    ieee = _bits(fs.fast_sqrt(jnp.asarray(xz)))
    assert np.array_equal(c, ieee & np.uint64(0xFFFFFFFF00000000))


# ---------------------------------------------------------------------------------------------
# special values, invariants, transforms


def test_ieee_special_values(dtype):
    f = np.dtype(jnp.dtype(dtype).name)
    tiny = np.finfo(f).smallest_subnormal
    x = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, -1.0, -tiny, 1.0, 4.0, 0.25, np.finfo(f).max], f)
    r = np.asarray(fs.fast_sqrt(jnp.asarray(x)))
    assert r.dtype == f
    assert r[0] == 0 and not np.signbit(r[0]) and r[1] == 0 and np.signbit(r[1])
    assert r[2] == np.inf and np.all(np.isnan(r[3:7]))
    assert np.array_equal(r[7:10], np.array([1.0, 2.0, 0.5], f))
    assert 0 < r[10] <= np.sqrt(x[10].astype(np.float64))
    # every subnormal exponent: one-bit patterns and random ones, with the same relative bound
    m = 23 if f == np.float32 else 52
    uint = np.uint32 if f == np.float32 else np.uint64
    pats = np.concatenate([uint(1) << np.arange(m, dtype=uint),
                           np.random.default_rng(1).integers(1, 2**m, 2000).astype(uint)])
    sub = pats.view(f)
    rs = np.asarray(fs.fast_sqrt(jnp.asarray(sub))).astype(np.float64)
    t = np.sqrt(sub.astype(np.float64))
    eps = rs / t - 1
    lo, _ = fs.error_bound(14, f)
    assert np.all(rs <= t) and eps.min() > lo + MARGIN


def test_scaling_exact_at_powers_of_four_and_monotone(dtype):
    f = jnp.dtype(dtype)
    rng = np.random.default_rng(3)
    x = np.sort(np.exp(rng.uniform(-40, 40, 20000))).astype(f)
    r = np.asarray(fs.fast_sqrt(jnp.asarray(x)))
    assert np.all(np.diff(r) >= 0)
    r4 = np.asarray(fs.fast_sqrt(jnp.asarray(4 * x)))
    assert np.array_equal(r4, 2 * r)
    k = np.arange(-30, 31)
    p4 = (4.0**k).astype(f)
    assert np.array_equal(np.asarray(fs.fast_sqrt(jnp.asarray(p4))), (2.0**k).astype(f))


def test_jit_vmap_and_the_derivative(dtype):
    f = jnp.dtype(dtype)
    # 0, 60 positives, then +inf, -1, NaN (one shape, one compilation per function)
    x = jnp.asarray(np.concatenate([[0.0], np.linspace(0.5, 9, 60), [np.inf, -1.0, np.nan]]), f)
    r = fs.fast_sqrt(x)
    assert np.array_equal(np.asarray(jax.jit(jax.vmap(lambda v: fs.fast_sqrt(v, 14)))(x)), np.asarray(r), equal_nan=True)
    g = np.asarray(jax.jit(jax.vmap(jax.grad(fs.fast_sqrt)))(x), np.float64)
    true = 0.5 / np.sqrt(np.asarray(x[1:61], np.float64))
    assert np.all(np.abs(g[1:61] / true - 1) < 2.0**-13) and g[0] == np.inf  # like jnp.sqrt at 0
    # jnp.sqrt's values at the ends: 0 at +inf (it was inf / inf = NaN), NaN for negatives and NaN
    assert g[61] == 0 and np.all(np.isnan(g[62:]))


def test_bad_arguments():
    for bad in (0, 22, 1.5, True, "14"):
        with pytest.raises(ValueError, match="table_bits"):
            fs.fast_sqrt(jnp.ones(3), table_bits=bad)
    with pytest.raises(ValueError, match="compat"):
        fs.fast_sqrt(jnp.ones(3), compat="posix")
    with pytest.raises(ValueError, match="float64"):
        fs.fast_sqrt(jnp.ones(3, jnp.float32), compat="c")
    with pytest.raises(ValueError, match="64-bit"):
        fs.make_table(14, jnp.float64)  # uint64 entries need x64
    with pytest.raises(ValueError, match="dtype"):
        fs.error_bound(14, jnp.int32)
    with pytest.raises(ValueError, match="real"):
        fs.fast_sqrt(jnp.ones(3, jnp.complex64))


# ---------------------------------------------------------------------------------------------
# the gem's statements about its parameters


def test_any_power_of_two_is_a_valid_table_size_and_the_shift_rule():
    # p. 48: "must be a power of four"; quadrupling the table subtracts two from MANT_SHIFTS. In general
    # MANT_SHIFTS = 21 - log2(SQRT_TAB_SIZE), so doubling subtracts one and every power of two works; the
    # odd-n sizes pass the same bound test above (test_ieee_bound_holds_and_is_tight_for_every_table_size).
    for size, shift in ((16384, 7), (4096, 9), (1024, 11), (256, 13)):  # the gem's listed pairs
        n = size.bit_length() - 1
        assert 21 - n == shift and fs.make_table(n, compat="c").shape == (size,)
    assert fs.make_table(13, compat="c").shape == (8192,)  # 8192 = 2**13 is no power of four
    lo13, lo14 = fs.error_bound(13, compat="c")[0], fs.error_bound(14, compat="c")[0]
    assert lo14 > lo13 > 2 * lo14  # halfway between, as a table between the two powers of four should be


def test_table_memory_and_word_order():
    tab = fs.make_table(14, compat="c")
    assert tab.dtype == jnp.uint32 and tab.nbytes == 64 * 1024  # 16384 ints, 64 KiB
    assert int(jnp.max(tab)) < 2**20 and int(tab[0]) == 0
    # MOST_SIG_OFFSET = 1 on a little-endian machine: the second 32-bit word of 1.0 holds sign and exponent
    words = np.array([1.0]).view(np.uint32)
    assert words[1] == (1023 << 20) if np.little_endian else words[0] == (1023 << 20)


def test_a_table_of_ones_own(x64):
    # fast_sqrt(x, table=...) runs any table in make_table's layout; a wrong layout is refused
    x = jnp.asarray(np.exp(np.random.default_rng(9).uniform(-30, 30, 512)), jnp.float32)
    for n in (3, 14):
        own = fs.fast_sqrt(x, table=fs.make_table(n, jnp.float32))
        assert np.array_equal(np.asarray(own), np.asarray(fs.fast_sqrt(x, table_bits=n)))
    xd = jnp.asarray(np.asarray(x, np.float64))
    own = fs.fast_sqrt(xd, table=fs.make_table(9, jnp.float64))
    assert np.array_equal(np.asarray(own), np.asarray(fs.fast_sqrt(xd, 9)))
    for bad in (np.zeros(12, np.uint32), np.zeros(16, np.int32), np.zeros((4, 4), np.uint32), np.zeros(16, np.uint64)):
        with pytest.raises(ValueError, match="table"):
            fs.fast_sqrt(x, table=bad)
    # an entry that does not fit the fraction field would spill into the exponent (2**30 in float32 gave inf):
    # refused outside jit, for every format
    assert np.array_equal(np.asarray(fs.fast_sqrt(xd, compat="c", table=fs.make_table(9, compat="c"))),
                          np.asarray(fs.fast_sqrt(xd, 9, "c")))  # a valid "c" table (20-bit entries) is accepted
    too_big = ((x, 2**23, np.uint32), (xd, 2**52, np.uint64), (xd, 2**20, np.uint32))
    for (v, limit, dt), compat in zip(too_big, ("ieee", "ieee", "c")):
        t = np.asarray(fs.make_table(4, v.dtype, compat)).copy()
        t[3] = limit
        with pytest.raises(ValueError, match="fraction bits"):
            fs.fast_sqrt(v, compat=compat, table=t.astype(dt))


def test_struct_model_keeps_the_low_word_and_is_not_monotone():
    # the reference model itself shows the C's quirks, independently of the module
    tab = model_table(14)
    one = int(np.array([1.0]).view(np.uint64)[0])
    x1, x2 = one | 0xFFFFFFFF, one + (1 << 32)  # x1 < x2: the low word all ones, then the next high word
    r1, r2 = model_fsqrt_bits(x1, tab, 14), model_fsqrt_bits(x2, tab, 14)
    assert r1 & 0xFFFFFFFF == 0xFFFFFFFF and r2 & 0xFFFFFFFF == 0  # the input's low word, kept
    f1, f2 = (np.array([r1, r2], np.uint64).view(np.float64)).tolist()
    assert f1 > f2 and f1 > math.sqrt(_double(x1 >> 32, x1 & 0xFFFFFFFF))  # not monotone; above the true root
