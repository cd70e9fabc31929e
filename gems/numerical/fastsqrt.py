"""Table-driven square root by bit surgery (GG III, II.1, Steve Hill; after Lalonde and Dawson, GG I).

A positive normal float is $x = (1 + f)\\,2^{e}$. Write $e = 2k + p$ with $p \\in \\{0, 1\\}$ the parity
of the exponent; then $\\sqrt{x} = \\sqrt{(1 + f)\\,2^{p}}\\;2^{k}$, and $(1 + f)\\,2^{p}$ lies in $[1, 4)$.
The new exponent $k$ is a shift of the old one; the new significand, $\\sqrt{(1 + f)\\,2^p} \\in [1, 2)$, is
looked up in a table indexed by the parity bit and the top ``table_bits - 1`` bits of the fraction $f$. Both
halves are integer work on the float's bit pattern (``lax.bitcast_convert_type``); no floating-point
operation touches the value.

Two conventions are offered:

``compat="ieee"`` (the default, float32 or float64)
    The corrected routine. The table entry of a bucket $[L, U)$ is $\\sqrt{L}$ *truncated* to the format's
    fraction bits (23 or 52), the result's fraction is the entry and nothing else, so the result never
    exceeds $\\sqrt{x}$, is exact at powers of 4, and is monotone in $x$. Its relative error obeys
    $-(2^{-n} + 2^{-m}) < \\varepsilon \\le 0$ for a table of $2^n$ entries and $m$ fraction bits
    (:func:`error_bound`). Special values follow IEEE 754 ``sqrt``: $\\pm 0 \\to \\pm 0$, $+\\infty \\to
    +\\infty$, NaN $\\to$ NaN, negative $\\to$ NaN; subnormals are normalised with integer operations
    (``lax.clz``), so they get the same relative bound. (XLA on a CPU flushes subnormals to zero in float
    arithmetic and comparisons, as GPU float32 kernels commonly do, so there ``jnp.sqrt`` returns 0 for them;
    this routine does not.)
``compat="c"`` (float64 only)
    Bit for bit what the book's ``sqrt.c`` computes, as described in the design notes: only the most
    significant 32-bit word is rewritten (sign, 11 exponent bits, the top 20 fraction bits, taken from a table
    of $\\sqrt{L}$ correctly rounded to double and cut to 20 bits); the exponent arithmetic is unsigned 32-bit
    and wraps; the low word of the input is kept; only ``x == 0`` (either sign) is special-cased and returns
    ``+0.0``. Consequences, all reproduced: the result can exceed $\\sqrt{x}$ by up to $2^{-21}$ relative and is
    not monotone within a bucket; ``-4 -> -0.0``, ``inf -> 2**512``, subnormals and NaN give finite garbage.

Gradients: the lookup is a step function, whose derivative is zero almost everywhere. As an approximation of
$\\sqrt{x}$ it is given the derivative of the function it approximates, evaluated through itself:
$d\\,\\mathrm{fast\\_sqrt}(x)/dx = \\mathrm{fast\\_sqrt}(x) / (2x)$, with ``jnp.sqrt``'s values at the ends:
``inf`` at 0 (and at subnormals, which the float division flushes to zero on a CPU, as for ``jnp.sqrt``), 0 at
$+\\infty$, NaN for negatives and NaN (in ``"c"``, ``fast_sqrt(x) / (2x)`` of whatever the C returns there).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from gems import _validate

__all__ = ["fast_sqrt", "make_table", "error_bound", "FRACTION_BITS", "C_FRACTION_BITS", "MAX_TABLE_BITS"]

FRACTION_BITS = {"float32": 23, "float64": 52}
"""Fraction (explicit mantissa) bits of each format: the ``m`` of the error bound in ``compat="ieee"``."""
C_FRACTION_BITS = 20
"""Fraction bits that ``sqrt.c`` keeps in its table and rewrites: those of the most significant 32-bit word."""
MAX_TABLE_BITS = {"c": 21, "ieee": 21}
"""Largest ``table_bits``: ``sqrt.c`` indexes with the parity bit and at most its 20 high-word bits."""
C_TABLE_BITS = 14
"""The gem's table: ``SQRT_TAB_SIZE = 16384 = 2**14`` entries, ``MANT_SHIFTS = 21 - 14 = 7``."""

_FORMAT = {  # name: (uint dtype, int dtype, exponent bits, fraction bits)
    "float32": (jnp.uint32, jnp.int32, 8, 23),
    "float64": (jnp.uint64, jnp.int64, 11, 52),
}


# ---------------------------------------------------------------------------------------------
# the tables (built once per size on the host, in exact arithmetic where it matters)


def _lower_edges(table_bits: int) -> np.ndarray:
    """The lower edges L of the 2**table_bits buckets: 1 + i/2**(n-1) in [1, 2), then twice that, in [2, 4)."""
    half = 2 ** (table_bits - 1)
    base = 1.0 + np.arange(half, dtype=np.float64) / half  # exact: at most 24 significant bits
    return np.concatenate([base, 2.0 * base])


def _floor_sqrt(v: np.ndarray) -> np.ndarray:
    """The largest double s with s*s <= v (v in [1, 4)): the square root rounded *down*, decided exactly.

    ``np.sqrt`` rounds to nearest; whether it rounded up is decided by the sign of s*s - v, computed
    exactly with Dekker's product (Veltkamp's split into 26-bit halves; numpy never contracts to FMA).
    """
    s = np.sqrt(v)
    c = s * 134217729.0  # 2**27 + 1
    hi = c - (c - s)
    lo = s - hi
    p = s * s
    err = (((hi * hi - p) + hi * lo) + lo * hi) + lo * lo  # s*s == p + err exactly
    over = (p - v) + err > 0  # p - v is exact (Sterbenz); the sign of the rounded sum is the exact sign
    return (s.view(np.uint64) - over.astype(np.uint64)).view(np.float64)  # one float down where it was above


@functools.lru_cache(maxsize=None)
def _table_np(table_bits: int, fmt: str, compat: str) -> np.ndarray:
    edges = _lower_edges(table_bits)
    if compat == "c":
        # sqrt.c: sqrt of the edge correctly rounded to double, then the high word's 20 fraction bits
        bits = np.sqrt(edges).view(np.uint64)
        return ((bits >> np.uint64(32)) & np.uint64(0xFFFFF)).astype(np.uint32)
    frac = (_floor_sqrt(edges).view(np.uint64) & np.uint64(2**52 - 1)) >> np.uint64(52 - FRACTION_BITS[fmt])
    return frac.astype(np.uint32 if fmt == "float32" else np.uint64)


# ---------------------------------------------------------------------------------------------
# argument checks (static: they run outside and inside jit alike)


def _check_static(table_bits, compat: str, fmt: str, need_x64: bool = True) -> None:
    if compat not in ("c", "ieee"):
        raise ValueError(f'compat must be "c" (bit-exact sqrt.c) or "ieee" (corrected), got {compat!r}')
    if isinstance(table_bits, bool) or not isinstance(table_bits, (int, np.integer)):
        raise ValueError(f"table_bits must be a Python int (the table has 2**table_bits entries), got {table_bits!r}")
    hi = MAX_TABLE_BITS[compat]
    if not 1 <= int(table_bits) <= hi:
        raise ValueError(f"table_bits must be in 1..{hi} for compat={compat!r}, got {table_bits}")
    if fmt not in _FORMAT:
        raise ValueError(f"dtype must be float32 or float64, got {fmt}")
    if compat == "c" and fmt != "float64":
        raise ValueError(
            'compat="c" reproduces sqrt.c, which works on IEEE doubles: pass a float64 array '
            f"(with jax_enable_x64 on), got {fmt}"
        )
    if need_x64 and fmt == "float64" and not jax.config.jax_enable_x64:
        raise ValueError("float64 needs 64-bit JAX: use jax.enable_x64(True) or jax_enable_x64")


def _fmt_name(dtype) -> str:
    try:
        return jnp.dtype(dtype).name
    except TypeError as err:
        raise ValueError(f"dtype must be float32 or float64, got {dtype!r}") from err


def make_table(table_bits: int = C_TABLE_BITS, dtype=jnp.float32, compat: str = "ieee") -> jax.Array:
    """The square-root table of ``2**table_bits`` entries.

    Parameters
    ----------
    table_bits : int
        $n$, the number of index bits: the exponent's parity and the top $n - 1$ fraction bits. Any value in
        ``1..21`` (the most ``sqrt.c`` allows: the parity bit and all 20 high-word fraction bits); the gem's
        16384-entry table is ``table_bits=14``.
    dtype : float32 or float64
        The float format the table serves (``compat="c"`` implies float64).
    compat : {"ieee", "c"}
        ``"ieee"``: entry $i$ is the fraction of $\\sqrt{L_i}$ rounded *down* to 23 (float32) or 52 (float64)
        bits, decided exactly. ``"c"``: the fraction of ``sqrt(L_i)`` correctly rounded to double, cut to its
        top 20 bits, as ``sqrt.c``'s ``init_sqrt_tab`` stores it.

    Returns
    -------
    table : (2**table_bits,) uint32 (uint64 for float64 in ``"ieee"``)
        Entries $0 \\dots 2^{n-1} - 1$ serve even exponents, bucket lower edges $L_i = 1 + i/2^{n-1}$;
        entries $2^{n-1} \\dots 2^n - 1$ serve odd exponents, $L = 2(1 + i/2^{n-1})$. The value of an entry
        $t$ is $1 + t/2^{m}$ with $m$ = 23, 52 or 20 fraction bits.
    """
    fmt = "float64" if compat == "c" else _fmt_name(dtype)
    _check_static(table_bits, compat, fmt, need_x64=compat == "ieee")  # uint64 entries need x64
    return jnp.asarray(_table_np(int(table_bits), fmt, compat))


def error_bound(table_bits: int = C_TABLE_BITS, dtype=jnp.float32, compat: str = "ieee") -> tuple[float, float]:
    """Bounds ``(lower, upper)`` on the relative error $\\varepsilon = \\mathrm{fast\\_sqrt}(x)/\\sqrt{x} - 1$.

    For every positive finite $x$ (subnormals included in ``"ieee"``; positive normal doubles in ``"c"``),
    ``lower < eps <= upper`` with, for a table of $2^n$ entries and $m$ fraction bits per entry,

    * ``"ieee"``: ``lower = -(2**-n + 2**-m)``, ``upper = 0`` ($m$ = 23 or 52);
    * ``"c"``: ``lower = -(2**-n + 2**-20)``, ``upper = 2**-21`` (the kept low word can push the result above
      $\\sqrt{x}$; then the inequality ``eps < upper`` is strict as well).

    Notes
    -----
    A bucket $[L, U)$ has $U/L \\le 1 + 2^{1-n}$, so $\\sqrt{L/x} > 1/\\sqrt{1 + 2^{1-n}} > 1 - 2^{-n}$; cutting
    $\\sqrt{L} \\in [1, 2)$ to $m$ fraction bits loses a factor above $1 - 2^{-m}$; the product of the two
    factors exceeds $1 - 2^{-n} - 2^{-m}$. Both factors are $\\le 1$, hence $\\varepsilon \\le 0$. GG III, II.1,
    p. 48 states no bound; any power of two works as a table size, not only powers of four.
    """
    fmt = "float64" if compat == "c" else _fmt_name(dtype)
    _check_static(table_bits, compat, fmt, need_x64=False)
    if compat == "c":
        return -(2.0**-table_bits + 2.0**-C_FRACTION_BITS), 2.0**-21
    return -(2.0**-table_bits + 2.0 ** -FRACTION_BITS[fmt]), 0.0


# ---------------------------------------------------------------------------------------------
# the lookups (pure bit surgery)


def _lookup_ieee(x: jax.Array, table: jax.Array, n) -> jax.Array:
    # Integer operations only: XLA on a CPU flushes subnormal floats to zero in arithmetic and
    # comparisons, so even "x == 0" would be wrong for them. Selects and bitcasts keep every bit.
    # n (index bits) is a Python int in the public path; the tests also pass it traced, with a padded table
    uint, sint, ebits, mbits = _FORMAT[x.dtype.name]
    n = jnp.asarray(n, uint)
    bias = 2 ** (ebits - 1) - 1
    width = 1 + ebits + mbits
    bits = lax.bitcast_convert_type(x, uint)
    mag = bits & uint(2 ** (width - 1) - 1)  # |x| as an integer
    inf_bits = uint((2**ebits - 1) << mbits)
    field = (mag >> mbits).astype(sint)  # biased exponent, 0 for zeros and subnormals
    # a subnormal 0.f * 2**(1 - bias): move its leading one up to the hidden-bit position
    shift = jnp.where(field == 0, lax.clz(mag).astype(sint) - ebits, 0)
    frac = (mag << jnp.maximum(shift, 0).astype(uint)) & uint(2**mbits - 1)
    e = jnp.where(field == 0, 1 - bias - shift, field - bias)  # unbiased exponent, signed
    parity = (e & 1).astype(uint)  # two's complement: -1 & 1 == 1
    k = e >> 1  # arithmetic shift: floor(e / 2)
    idx = (parity << (n - 1)) | (frac >> (uint(mbits + 1) - n))
    out = ((k + bias).astype(uint) << mbits) | table[idx].astype(uint)
    r = lax.bitcast_convert_type(out, x.dtype)
    negative = (bits >> (width - 1)) == 1
    r = jnp.where(negative, jnp.asarray(jnp.nan, x.dtype), r)
    return jnp.where((mag == 0) | (mag > inf_bits) | (bits == inf_bits), x, r)  # +-0, NaN, +inf pass through


def _lookup_c(x: jax.Array, table: jax.Array, n) -> jax.Array:
    shift = jnp.uint32(21) - jnp.asarray(n, jnp.uint32)  # MANT_SHIFTS
    bits = lax.bitcast_convert_type(x, jnp.uint64)
    hi = (bits >> 32).astype(jnp.uint32)
    lo = bits & jnp.uint64(0xFFFFFFFF)
    e = (hi >> 20) - jnp.uint32(1023)  # unsigned, sign bit included: wraps like C
    m = hi & jnp.uint32(0xFFFFF)
    m = jnp.where((e & 1) == 1, m | jnp.uint32(1 << 20), m)
    e = e >> 1  # logical shift of the unsigned value
    new_hi = table[m >> shift] | ((e + jnp.uint32(1023)) << 20)  # wraps modulo 2**32
    r = lax.bitcast_convert_type((new_hi.astype(jnp.uint64) << 32) | lo, jnp.float64)
    is_zero = (bits << 1) == 0  # +0 and -0, tested on the bits (a float compare would flush subnormals)
    return jnp.where(is_zero, jnp.zeros((), jnp.float64), r)


@functools.lru_cache(maxsize=None)
def _table_device(table_bits: int, fmt: str, compat: str) -> jax.Array:
    return jnp.asarray(_table_np(table_bits, fmt, compat))  # called outside traces only (a cached tracer would leak)


@functools.partial(jax.custom_jvp, nondiff_argnums=(2,))
def _fast_sqrt(x, table, compat):
    n = int(table.shape[0]).bit_length() - 1
    return (_lookup_c if compat == "c" else _lookup_ieee)(x, table, n)


@_fast_sqrt.defjvp
def _fast_sqrt_jvp(compat, primals, tangents):
    (x, table), (t, _) = primals, tangents
    r = _fast_sqrt(x, table, compat)
    # float arithmetic here, as in jnp.sqrt's derivative: a subnormal x is flushed to 0 on a CPU (slope inf)
    safe = jnp.where((x == 0) | jnp.isinf(x), jnp.ones_like(x), x)
    slope = jnp.where(x == 0, jnp.asarray(jnp.inf, x.dtype), 0.5 * r / safe)
    slope = jnp.where(x == jnp.inf, jnp.zeros_like(x), slope)  # d sqrt/dx -> 0 at +inf (not inf / inf)
    return r, slope * t


_fast_sqrt_jit = jax.jit(_fast_sqrt, static_argnums=(2,))


def fast_sqrt(x, table_bits: int = C_TABLE_BITS, compat: str = "ieee", table=None) -> jax.Array:
    """Square root by table lookup and bit surgery (GG III, II.1).

    Parameters
    ----------
    x : (...) float32 or float64 array
        Any values (integers are promoted to the default float). ``compat="c"`` needs float64.
    table_bits : int, static
        $n$: the table has $2^n$ entries, indexed by the exponent's parity and the top $n - 1$ fraction bits
        (``MANT_SHIFTS = 21 - n`` in ``sqrt.c``). Default 14, the gem's ``SQRT_TAB_SIZE = 16384``. Any
        power of two works, not only the powers of four the gem asks for.
    compat : {"ieee", "c"}, static
        ``"ieee"``: the corrected routine (IEEE special values, result never above $\\sqrt{x}$, monotone).
        ``"c"``: the output of the book's ``sqrt.c`` bit for bit (see the module docstring).
    table : (2**n,) unsigned integer array, optional
        A table of your own in the layout of :func:`make_table` (uint32 for float32 and for ``"c"``, uint64
        for float64), each entry below ``2**m`` ($m$ = 23, 52, or 20 for ``"c"``; checked outside ``jit``, and
        under ``jit`` a larger entry spills into the exponent field): it replaces the built one and
        ``table_bits`` is ignored. The bounds of :func:`error_bound` are then yours to prove.

    Returns
    -------
    (...) array of x's dtype
        ``compat="ieee"``: $-(2^{-n} + 2^{-m}) < \\mathrm{fast\\_sqrt}(x)/\\sqrt{x} - 1 \\le 0$ for positive
        finite $x$ ($m$ = 23 or 52), exact at $x = 4^k$, and ``fast_sqrt(4 * x) == 2 * fast_sqrt(x)`` while
        neither side over- or underflows.

    Notes
    -----
    jit- and vmap-able (elementwise; ``table_bits`` and ``compat`` are static). Nothing is checked on the
    values: every input has a defined output, inside ``jit`` and out. The derivative is
    ``fast_sqrt(x) / (2 x)`` (see the module docstring).

    Examples
    --------
    >>> float(fast_sqrt(jnp.float32(16.0)))
    4.0
    """
    x = _validate.as_float(x)
    fmt = x.dtype.name
    if table is not None:
        table = jnp.asarray(table)
        size = table.shape[0] if table.ndim == 1 else 0
        want = jnp.uint64 if (fmt == "float64" and compat == "ieee") else jnp.uint32
        if table.ndim != 1 or size < 2 or size & (size - 1) or table.dtype != want:
            raise ValueError(f"table must be a 1-d {jnp.dtype(want).name} array of 2**n entries, got "
                             f"{table.dtype} of shape {table.shape}")
        table_bits = size.bit_length() - 1
    _check_static(table_bits, compat, fmt)
    if table is not None:
        m = C_FRACTION_BITS if compat == "c" else FRACTION_BITS[fmt]
        # an entry of m + 1 bits or more would spill into the exponent field (checked only outside jit)
        _validate.check_values(lambda t: t < np.asarray(2**m, t.dtype), table,
                               f"table entries are fractions of {m} fraction bits: each must be < 2**{m}")
    if table is None:  # under the caller's trace the (NumPy) table becomes one of its constants
        tracing = isinstance(x, jax.core.Tracer)
        table = (_table_np if tracing else _table_device)(int(table_bits), fmt, compat)
    return _fast_sqrt_jit(x, table, compat)
