"""Interval arithmetic with outward rounding (GG III, II.4, Rokne, pp. 61-66).

An :class:`Interval` is a ``NamedTuple(lo, hi)`` of two arrays of the same shape and dtype, so it is a
JAX pytree as it stands: batches of intervals are arrays of endpoints, and every function here works
under ``jit`` and ``vmap``, in float32 and float64. The operations follow Moore's definitions

* ``[a, b] + [c, d] = [a + c, b + d]``, ``[a, b] - [c, d] = [a - d, b - c]``,
* ``[a, b] · [c, d] = [min(ac, ad, bc, bd), max(ac, ad, bc, bd)]``,
* ``[a, b] / [c, d] = [a, b] · [1/d, 1/c]`` when ``0 ∉ [c, d]`` (computed from the four quotients, one
  rounding each), and the closed hull of the extended quotient otherwise (see :func:`div`),

plus :func:`power` (integer exponents, dependency-aware), :func:`sqrt`, the three-valued predicates
(:func:`less`, :func:`less_equal`, :func:`equal`, :func:`contains`), the interval Newton method
(:func:`newton`) and a guaranteed first-root finder for ray-implicit-surface intersections
(:func:`first_root`).

**Rounding.** XLA has no directed rounding modes, so every endpoint that comes out of a rounded
operation is pushed one unit in the last place outward with ``jnp.nextafter``. IEEE 754 ``+ - × ÷`` and
``sqrt`` are correctly rounded (error at most half an ulp), so one ulp is enough. Which operations
need it:

* exact, never widened: negation, ``abs``, ``min``/``max`` (endpoint selection), comparisons,
  :func:`intersect`, :func:`hull`, products with a zero factor, sums with a zero term or of opposite
  numbers, quotients with a zero numerator;
* widened by one ulp per endpoint: every other sum, difference, product, quotient and square root;
  :func:`power` widens once per multiplication of its binary exponentiation.

**Underflow.** XLA on the CPU runs with flush-to-zero *and* denormals-are-zero (measured: in float32
``1e-45 * 2**100`` gives 0, and ``2**-126 * 0.75`` gives 0). So a subnormal endpoint is read as zero and
a subnormal result comes out as zero, and a one-ulp widening would not cover that. Two rules fix it:
the constructors (:func:`interval`, :func:`point`, :func:`enclose`, and plain numbers given to an
operation) move subnormal endpoints outward onto the grid of zero and normal numbers (a positive
subnormal lower bound becomes 0, a positive subnormal upper bound becomes the smallest normal number
``tiny``, and symmetrically for negative ones), and the rounding never produces a subnormal: a rounded
result that is zero but not known to be exact becomes ``[-tiny, tiny]``, a positive lower bound
``<= tiny`` becomes 0. So no endpoint made by this module is subnormal (an ``Interval(lo, hi)`` built by
hand with subnormal endpoints bypasses the first rule: use :func:`interval`). On hardware with gradual
underflow both rules are merely a little wider than necessary. **Overflow** needs nothing special: a finite true value that rounds to ``+inf``
gets the lower bound ``nextafter(inf, -inf)``, the largest finite number.

**Special values.** Infinite endpoints are allowed (unbounded intervals, ``0 · ∞`` taken as 0). An
interval with a NaN endpoint means *empty*: it is what :func:`intersect` returns for disjoint intervals
and :func:`sqrt` for negative ones, it propagates through arithmetic, and the predicates answer
``UNKNOWN`` for it. Outside ``jit`` :func:`interval` (and every operation) raises ``ValueError`` on an
inverted interval (``lo > hi``), on ``lo = +inf`` or ``hi = -inf``; under ``jit`` the values cannot be
seen and an inverted interval is treated as written (the results are then meaningless).

**Gradients.** Endpoints of outward-rounded operations are step functions of their inputs at the
scale of one ulp (``jnp.nextafter`` has no derivative), so the module is not meant to be differentiated.

References: R. E. Moore, *Interval Analysis* (1966); G. Alefeld and J. Herzberger, *Introduction to
Interval Computations* (1983); J. Rokne, "Interval arithmetic", Graphics Gems III (1992), pp. 61-66.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from gems._validate import as_float, is_concrete

__all__ = [
    "Interval",
    "interval",
    "point",
    "enclose",
    "entire",
    "empty",
    "is_empty",
    "width",
    "midpoint",
    "neg",
    "add",
    "sub",
    "mul",
    "div",
    "div_checked",
    "power",
    "sqrt",
    "intersect",
    "hull",
    "TRUE",
    "UNKNOWN",
    "FALSE",
    "less",
    "less_equal",
    "equal",
    "contains",
    "certainly",
    "possibly",
    "newton",
    "horner",
    "derivative_coeffs",
    "first_root",
    "NO_ROOT",
    "CERTIFIED",
    "POSSIBLE",
    "GAVE_UP",
]


class Interval(NamedTuple):
    """A batch of closed intervals ``[lo, hi]``: two arrays of the same shape and floating dtype.

    A ``NamedTuple`` is a JAX pytree, so intervals pass through ``jit``, ``vmap``, ``lax.while_loop``
    and friends unchanged. Build them with :func:`interval` (which checks them outside ``jit``),
    :func:`point` or :func:`enclose`.
    """

    lo: jax.Array
    hi: jax.Array


# --- construction and validation ---------------------------------------------------------------------


def _check(x: Interval, name: str = "interval") -> None:
    """Raise ValueError for inverted or impossible intervals (concrete arrays only; NaN means empty)."""
    if not is_concrete(x.lo, x.hi):
        return
    lo, hi = np.asarray(x.lo), np.asarray(x.hi)
    with np.errstate(invalid="ignore"):
        bad = lo > hi
        if np.any(bad):
            i = np.argwhere(np.broadcast_to(bad, np.broadcast_shapes(lo.shape, hi.shape)))[0]
            lo_i = np.broadcast_to(lo, bad.shape)[tuple(i)]
            hi_i = np.broadcast_to(hi, bad.shape)[tuple(i)]
            raise ValueError(f"{name}: lower endpoint above upper endpoint (lo={lo_i!r} > hi={hi_i!r} at index {tuple(i)})")
        if np.any(lo == np.inf) or np.any(hi == -np.inf):
            raise ValueError(f"{name}: an interval must have lo < +inf and hi > -inf (got [+inf, ...] or [..., -inf])")


def interval(lo, hi=None) -> Interval:
    """Build an interval ``[lo, hi]`` (or the point interval ``[lo, lo]`` when ``hi`` is omitted).

    Parameters
    ----------
    lo, hi : array_like, broadcastable
        Endpoints. They are broadcast to a common shape and promoted to a common floating dtype.

    Returns
    -------
    Interval
        Endpoint arrays of the broadcast shape.

    Raises
    ------
    ValueError
        Outside ``jit``, if ``lo > hi`` anywhere, or ``lo = +inf`` or ``hi = -inf``. NaN endpoints are
        accepted and mean the empty interval.
    """
    lo = as_float(lo, "lo")
    hi = lo if hi is None else as_float(hi, "hi")
    dt = jnp.result_type(lo, hi)
    lo, hi = jnp.broadcast_arrays(lo.astype(dt), hi.astype(dt))
    x = Interval(lo, hi)
    _check(x)
    return _flush_outward(x)


def point(x) -> Interval:
    """The degenerate interval ``[x, x]`` of the floating-point number(s) ``x`` (exact, no widening)."""
    x = as_float(x)
    return _flush_outward(Interval(x, x))


def enclose(x) -> Interval:
    """``[nextafter(x, -inf), nextafter(x, +inf)]``: an enclosure of a real number that ``x`` approximates.

    Use it for decimal constants: the float ``0.1`` is not one tenth, but ``enclose(0.1)`` contains it
    (the float nearest a real number is within half an ulp of it).
    """
    x = as_float(x)
    return _flush_outward(Interval(jnp.nextafter(x, -jnp.inf), jnp.nextafter(x, jnp.inf)))


def entire(shape=(), dtype=None) -> Interval:
    """The whole real line ``[-inf, +inf]``."""
    dtype = dtype or jnp.result_type(float)
    return Interval(jnp.full(shape, -jnp.inf, dtype), jnp.full(shape, jnp.inf, dtype))


def empty(shape=(), dtype=None) -> Interval:
    """The empty interval, represented by NaN endpoints."""
    dtype = dtype or jnp.result_type(float)
    return Interval(jnp.full(shape, jnp.nan, dtype), jnp.full(shape, jnp.nan, dtype))


def _kernel(static=()):
    """Run an operation as one jitted kernel (one compilation per shape instead of one per primitive when
    called eagerly; inlined under an outer ``jit``), after checking its concrete interval arguments."""

    def deco(fn):
        jf = jax.jit(fn, static_argnums=static)

        @functools.wraps(fn)
        def wrapper(*args):
            for a in args:
                if isinstance(a, Interval):
                    _check(a)
            return jf(*args)

        return wrapper

    return deco


def _as_interval(x) -> Interval:
    if isinstance(x, Interval):
        _check(x)
        return x
    return point(x)


def _pair(x, y) -> tuple[Interval, Interval]:
    x, y = _as_interval(x), _as_interval(y)
    dt = jnp.result_type(x.lo, y.lo)
    return (Interval(x.lo.astype(dt), x.hi.astype(dt)), Interval(y.lo.astype(dt), y.hi.astype(dt)))


@_kernel()
def is_empty(x: Interval) -> jax.Array:
    """True where the interval is empty (a NaN endpoint)."""
    return jnp.isnan(x.lo) | jnp.isnan(x.hi)


@_kernel()
def width(x: Interval) -> jax.Array:
    """``hi - lo``, rounded up (an upper bound of the true width; NaN for empty intervals)."""
    w = x.hi - x.lo
    return jnp.where(w == 0, w, jnp.nextafter(w, jnp.inf))


@_kernel()
def midpoint(x: Interval) -> jax.Array:
    """A floating-point number inside ``x``, close to its centre (0 for the entire line, no overflow)."""
    m = 0.5 * x.lo + 0.5 * x.hi
    m = jnp.where(jnp.isnan(m) & ~is_empty(x), jnp.zeros_like(m), m)  # [-inf, inf]
    big = jnp.finfo(x.lo.dtype).max
    m = jnp.clip(m, -big, big)
    return jnp.clip(m, x.lo, x.hi)


# --- directed rounding by one ulp, with the underflow rules ---------------------------------------------


def _int_type(dtype):
    return {2: jnp.int16, 4: jnp.int32, 8: jnp.int64}[jnp.dtype(dtype).itemsize]


def _subnormal(x: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(is subnormal, sign bit set), read from the bits (comparisons would see a subnormal as zero)."""
    info = jnp.finfo(x.dtype)
    it = _int_type(x.dtype)
    bits = lax.bitcast_convert_type(x, it)
    nbits = 8 * jnp.dtype(x.dtype).itemsize
    mag = bits & jnp.asarray((1 << (nbits - 1)) - 1, it)
    smallest_normal_bits = lax.bitcast_convert_type(jnp.asarray(info.smallest_normal, x.dtype), it)
    return (mag > 0) & (mag < smallest_normal_bits), bits < 0


@jax.jit
def _flush_outward(x: Interval) -> Interval:
    """Move subnormal endpoints outward onto {0} ∪ normal numbers (exact outward; see module notes)."""
    tiny = jnp.asarray(jnp.finfo(x.lo.dtype).smallest_normal, x.lo.dtype)
    zero = jnp.zeros((), x.lo.dtype)
    sub_lo, neg_lo = _subnormal(x.lo)
    sub_hi, neg_hi = _subnormal(x.hi)
    lo = jnp.where(sub_lo, jnp.where(neg_lo, -tiny, zero), x.lo)
    hi = jnp.where(sub_hi, jnp.where(neg_hi, -zero, tiny), x.hi)
    return Interval(lo, hi)


def _from_bits(b, dtype):
    return lax.bitcast_convert_type(b, dtype)


def _down(r: jax.Array, exact) -> jax.Array:
    """A lower bound of the true value of a correctly rounded result ``r`` (``exact``: no rounding happened).

    One ulp down (``nextafter(r, -inf)``, done on the bits), with the underflow rules of the module
    notes: an inexact zero becomes ``-tiny``, a positive result ``<= tiny`` becomes 0 (never a subnormal).
    """
    dt = r.dtype
    it = _int_type(dt)
    tiny = jnp.asarray(jnp.finfo(dt).smallest_normal, dt)
    b = lax.bitcast_convert_type(r, it)
    one = jnp.asarray(1, it)
    d = _from_bits(jnp.where(r > 0, b - one, b + one), dt)
    d = jnp.where((r > 0) & (r <= tiny), jnp.zeros((), dt), d)
    d = jnp.where(r == 0, -tiny, d)
    d = jnp.where((r == -jnp.inf) | jnp.isnan(r), r, d)
    return jnp.where(exact, r, d)


def _up(r: jax.Array, exact) -> jax.Array:
    """An upper bound of the true value of a correctly rounded result ``r``: ``-_down(-r)``."""
    return -_down(-r, exact)


def _outward(lo, e_lo, hi, e_hi):
    """``(_down(lo), _up(hi))`` in one pass over the stacked values (half the code under ``jit``)."""
    r = _down(jnp.stack([lo, -hi]), jnp.stack([jnp.broadcast_to(e_lo, lo.shape), jnp.broadcast_to(e_hi, hi.shape)]))
    return r[0], -r[1]


def _empty_if(res: Interval, cond) -> Interval:
    nan = jnp.asarray(jnp.nan, res.lo.dtype)
    return Interval(jnp.where(cond, nan, res.lo), jnp.where(cond, nan, res.hi))


# --- arithmetic -------------------------------------------------------------------------------------


@_kernel()
def neg(x) -> Interval:
    """``-[a, b] = [-b, -a]`` (exact)."""
    x = _as_interval(x)
    return Interval(-x.hi, -x.lo)


@_kernel()
def add(x, y) -> Interval:
    """``[a, b] + [c, d] = [a + c, b + d]``, each endpoint rounded outward.

    Parameters
    ----------
    x, y : Interval or array_like
        Broadcastable batches of intervals; plain numbers are taken as point intervals.

    Returns
    -------
    Interval
        An interval containing ``{s + t : s ∈ x, t ∈ y}``. A sum is exact (not widened) when a term is
        zero or the terms are opposite numbers.
    """
    x, y = _pair(x, y)
    lo, hi = x.lo + y.lo, x.hi + y.hi
    e_lo = (x.lo == 0) | (y.lo == 0) | (x.lo == -y.lo)
    e_hi = (x.hi == 0) | (y.hi == 0) | (x.hi == -y.hi)
    return Interval(*_outward(lo, e_lo, hi, e_hi))  # NaN (empty) propagates by itself


@_kernel()
def sub(x, y) -> Interval:
    """``[a, b] - [c, d] = [a - d, b - c]``, each endpoint rounded outward."""
    return add(x, neg(_as_interval(y)))


def _prod(a, b):
    zero = (a == 0) | (b == 0)
    return jnp.where(zero, jnp.zeros_like(a * b), a * b), zero  # 0 · inf = 0 for interval endpoints


@_kernel()
def mul(x, y) -> Interval:
    """``[a, b] · [c, d] = [min, max]`` of the four endpoint products, rounded outward.

    Each product is rounded once; the smallest is moved one ulp down and the largest one ulp up
    (``nextafter`` is monotone, so this equals the min of the four lowered products and the max of the
    four raised ones), and neither moves when every product equal to it is an exact zero. ``0 · ∞``
    counts as 0, so unbounded intervals work. Written as one chain of elementwise operations (no
    stacking), so XLA fuses it into a single loop: a small multiple of a plain product.
    """
    x, y = _pair(x, y)
    a, b, c, d = jnp.broadcast_arrays(x.lo, x.hi, y.lo, y.hi)
    (p1, e1), (p2, e2), (p3, e3), (p4, e4) = _prod(a, c), _prod(a, d), _prod(b, c), _prod(b, d)
    lo = jnp.minimum(jnp.minimum(p1, p2), jnp.minimum(p3, p4))
    hi = jnp.maximum(jnp.maximum(p1, p2), jnp.maximum(p3, p4))
    inexact_at = lambda v: ((p1 == v) & ~e1) | ((p2 == v) & ~e2) | ((p3 == v) & ~e3) | ((p4 == v) & ~e4)
    lo, hi = _down(lo, ~inexact_at(lo)), _up(hi, ~inexact_at(hi))
    return _empty_if(Interval(lo, hi), is_empty(x) | is_empty(y))


def _quot(a, c):
    exact = (a == 0) | (jnp.isinf(c) & jnp.isfinite(a))
    both_inf = jnp.isinf(a) & jnp.isinf(c)
    q = jnp.where(exact | both_inf, jnp.zeros_like(a), a / jnp.where(both_inf, jnp.ones_like(c), c))
    return q, exact


@_kernel()
def div_checked(x, y) -> tuple[Interval, jax.Array]:
    """Interval division with a flag: ``(x / y, 0 ∈ y)``.

    Parameters
    ----------
    x, y : Interval or array_like
        Numerator and denominator intervals (broadcastable batches).

    Returns
    -------
    quotient : Interval
        When ``0 ∉ y``: the hull of ``{s / t}`` from the four endpoint quotients, each rounded once and
        moved outward (a quotient is exact when its numerator is 0). When ``0 ∈ y``: the closed hull of
        the extended quotient ``{s / t : s ∈ x, t ∈ y, t ≠ 0}``: ``y = [0, 0]`` gives the empty interval
        unless ``0 ∈ x``; ``0 ∈ x`` gives ``[-inf, inf]``; ``x > 0`` with ``y = [0, d]`` gives
        ``[a/d, +inf]``, with ``y = [c, 0]`` gives ``[-inf, a/c]``, and with ``c < 0 < d`` (two half-lines)
        their hull ``[-inf, inf]``; symmetrically for ``x < 0``. ``∞/∞`` endpoint quotients count as 0.
    zero_in_denominator : bool array
        True where ``0 ∈ y``: the quotient there is unbounded (or empty), never a silent NaN.
    """
    x, y = _pair(x, y)
    a, b, c, d = jnp.broadcast_arrays(x.lo, x.hi, y.lo, y.hi)
    vals, exact = _quot(jnp.stack([a, a, b, b]), jnp.stack([c, d, c, d]))  # a/c, a/d, b/c, b/d
    r = _down(jnp.concatenate([vals, -vals]), jnp.concatenate([exact, exact]))
    dn, up = r[:4], -r[4:]
    lo, hi = jnp.min(dn, axis=0), jnp.max(up, axis=0)
    inf = jnp.asarray(jnp.inf, a.dtype)
    zero_in = (c <= 0) & (d >= 0)
    pos, negx = a > 0, b < 0
    c0, d0 = c == 0, d == 0
    ext_lo = jnp.where(pos & c0 & ~d0, dn[1], jnp.where(negx & d0 & ~c0, dn[2], -inf))
    ext_hi = jnp.where(pos & d0 & ~c0, up[0], jnp.where(negx & c0 & ~d0, up[3], inf))
    lo = jnp.where(zero_in, ext_lo, lo)
    hi = jnp.where(zero_in, ext_hi, hi)
    res = _empty_if(Interval(lo, hi), is_empty(x) | is_empty(y) | (c0 & d0 & (pos | negx)))
    return res, zero_in


@_kernel()
def div(x, y) -> Interval:
    """``x / y``; see :func:`div_checked` for the result when ``0 ∈ y`` (unbounded hull or empty)."""
    return div_checked(x, y)[0]


def _pow_nonneg(m: jax.Array, n: int) -> tuple[jax.Array, jax.Array]:
    """Lower and upper bounds of ``m**n`` for ``m >= 0`` by binary exponentiation, rounded outward."""
    lo = hi = None
    base_lo = base_hi = m
    k = n
    while k:
        if k & 1:
            if lo is None:
                lo, hi = base_lo, base_hi
            else:
                p, e = _prod(lo, base_lo)
                q, f = _prod(hi, base_hi)
                lo, hi = _outward(p, e, q, f)
        k >>= 1
        if k:
            p, e = _prod(base_lo, base_lo)
            q, f = _prod(base_hi, base_hi)
            base_lo, base_hi = _outward(p, e, q, f)
    return jnp.maximum(lo, 0), hi


@_kernel(static=(1,))
def power(x, n: int) -> Interval:
    """``{s**n : s ∈ x}`` for an integer ``n`` (static), rounded outward.

    Unlike ``x · x · ...`` this knows that the factors are the same number: ``power([-1, 2], 2)`` is
    ``[0, 4]``, not ``[-2, 4]``. Negative ``n`` is ``1 / power(x, -n)`` (see :func:`div` when ``0 ∈ x``);
    ``n = 0`` gives ``[1, 1]``.
    """
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool):
        raise ValueError(f"power: the exponent must be a Python integer, got {n!r}")
    x = _as_interval(x)
    n = int(n)
    if n < 0:
        return div(point(jnp.ones_like(x.lo)), power(x, -n))
    if n == 0:
        one = jnp.ones_like(x.lo)
        return _empty_if(Interval(one, one), is_empty(x))
    a, b = jnp.broadcast_arrays(x.lo, x.hi)
    p_lo, p_hi = _pow_nonneg(jnp.abs(jnp.stack([a, b])), n)  # both endpoints in one pass
    lo_a, lo_b, hi_a, hi_b = p_lo[0], p_lo[1], p_hi[0], p_hi[1]
    if n % 2 == 0:
        straddle = (a < 0) & (b > 0)
        lo = jnp.where(straddle, 0, jnp.where(a >= 0, lo_a, lo_b))
        hi = jnp.where(straddle, jnp.maximum(hi_a, hi_b), jnp.where(a >= 0, hi_b, hi_a))
    else:
        lo = jnp.where(a >= 0, lo_a, -hi_a)
        hi = jnp.where(b >= 0, hi_b, -lo_b)
    return _empty_if(Interval(lo.astype(a.dtype), hi.astype(a.dtype)), is_empty(x))


@_kernel()
def sqrt(x) -> Interval:
    """``{√s : s ∈ x, s >= 0}``, rounded outward; empty where ``x`` lies below 0.

    The negative part of ``x`` is cut off (``sqrt([-1, 4]) = [0, 2]``), as the IEEE 1788 standard does.
    """
    x = _as_interval(x)
    lo_in = jnp.maximum(x.lo, 0)
    lo, hi = jnp.sqrt(lo_in), jnp.sqrt(jnp.maximum(x.hi, 0))
    res = Interval(*_outward(lo, (lo_in == 0) | jnp.isinf(lo_in), hi, (x.hi <= 0) | jnp.isinf(x.hi)))
    return _empty_if(res, is_empty(x) | (x.hi < 0))


@_kernel()
def intersect(x, y) -> Interval:
    """``x ∩ y`` (exact); empty (NaN) where they are disjoint."""
    x, y = _pair(x, y)
    lo, hi = jnp.maximum(x.lo, y.lo), jnp.minimum(x.hi, y.hi)
    return _empty_if(Interval(lo, hi), ~(lo <= hi))


@_kernel()
def hull(x, y) -> Interval:
    """The smallest interval containing ``x`` and ``y`` (exact; an empty argument is ignored)."""
    x, y = _pair(x, y)
    ex, ey = is_empty(x), is_empty(y)
    lo = jnp.where(ex, y.lo, jnp.where(ey, x.lo, jnp.minimum(x.lo, y.lo)))
    hi = jnp.where(ex, y.hi, jnp.where(ey, x.hi, jnp.maximum(x.hi, y.hi)))
    return Interval(lo, hi)


# --- three-valued predicates --------------------------------------------------------------------------

TRUE, UNKNOWN, FALSE = 1, 0, -1


def _tri(certain, impossible, undecided) -> jax.Array:
    out = jnp.where(certain, TRUE, jnp.where(impossible, FALSE, UNKNOWN)).astype(jnp.int8)
    return jnp.where(undecided, jnp.int8(UNKNOWN), out)


@_kernel()
def less(x, y) -> jax.Array:
    """Three-valued ``x < y``: ``TRUE`` (1) if ``s < t`` for every ``s ∈ x, t ∈ y``, ``FALSE`` (-1) if for
    none, ``UNKNOWN`` (0) otherwise or when either interval is empty. int8 array of the broadcast shape."""
    x, y = _pair(x, y)
    return _tri(x.hi < y.lo, x.lo >= y.hi, is_empty(x) | is_empty(y))


@_kernel()
def less_equal(x, y) -> jax.Array:
    """Three-valued ``x <= y`` (see :func:`less`)."""
    x, y = _pair(x, y)
    return _tri(x.hi <= y.lo, x.lo > y.hi, is_empty(x) | is_empty(y))


@_kernel()
def equal(x, y) -> jax.Array:
    """Three-valued ``x = y``: ``TRUE`` only for equal point intervals, ``FALSE`` for disjoint ones."""
    x, y = _pair(x, y)
    same_point = (x.lo == x.hi) & (y.lo == y.hi) & (x.lo == y.lo)
    disjoint = (x.hi < y.lo) | (y.hi < x.lo)
    return _tri(same_point, disjoint, is_empty(x) | is_empty(y))


@_kernel()
def contains(x, p) -> jax.Array:
    """Three-valued ``p ∈ x``, the gem's three answers (p. 62).

    ``p`` is a number (a point interval: the answer is then ``TRUE`` or ``FALSE``) or an interval that
    encloses an unknown number: ``TRUE`` if ``p ⊆ x`` (definitely in), ``FALSE`` if ``p ∩ x = ∅``
    (definitely not in), ``UNKNOWN`` otherwise, and for empty arguments.
    """
    x, p = _pair(x, p)
    inside = (x.lo <= p.lo) & (p.hi <= x.hi)
    disjoint = (p.hi < x.lo) | (x.hi < p.lo)
    return _tri(inside, disjoint, is_empty(x) | is_empty(p))


def certainly(t) -> jax.Array:
    """True where a three-valued answer is ``TRUE``."""
    return jnp.asarray(t) == TRUE


def possibly(t) -> jax.Array:
    """True where a three-valued answer is not ``FALSE`` (``TRUE`` or ``UNKNOWN``)."""
    return jnp.asarray(t) != FALSE


# --- the interval Newton method --------------------------------------------------------------------


def _f_at_box_and_midpoint(f, x: Interval):
    """``(f(x), f([m, m]), m)`` from one call of ``f`` on the stacked pair (one copy of ``f`` under jit)."""
    m = midpoint(x)
    both = f(Interval(jnp.stack([x.lo, m]), jnp.stack([x.hi, m])))
    return Interval(both.lo[0], both.hi[0]), Interval(both.lo[1], both.hi[1]), point(m)


def _newton_step(f, df, x: Interval) -> Interval:
    m = point(midpoint(x))
    return intersect(x, sub(m, div(f(m), df(x))))


def newton(f, df, x0, max_iter: int = 64) -> tuple[Interval, jax.Array, jax.Array]:
    """Moore's interval Newton method ``X_{n+1} = (m(X_n) - F(m(X_n)) / F'(X_n)) ∩ X_n``.

    Parameters
    ----------
    f, df : callable
        Interval extensions of ``F`` and of its derivative: ``Interval -> Interval``, built from this
        module's operations (so that they enclose the true ranges).
    x0 : Interval
        Starting interval(s), any batch shape.
    max_iter : int
        Fixed cap on the number of steps (a ``lax.while_loop``; the loop stops earlier when no
        interval of the batch changes any more).

    Returns
    -------
    x : Interval
        The last iterate. It contains every zero of ``F`` in ``x0`` (Moore's theorem).
    empty : bool array
        True where an iterate became empty: then ``F`` has no zero in ``x0`` (a proof).
    steps : int32 scalar
        Steps taken.

    Notes
    -----
    When ``F'(X)`` contains 0, :func:`div` returns an unbounded interval and the step leaves ``X``
    unchanged: the method stalls rather than lose a root (split ``X`` first; :func:`first_root` does).
    """
    x0 = _as_interval(x0)

    def cond(state):
        x, prev, k = state
        changed = ~((x.lo == prev.lo) & (x.hi == prev.hi)) & ~is_empty(x)
        return (k < max_iter) & jnp.any(changed)

    def body(state):
        x, _, k = state
        nx = _newton_step(f, df, x)
        nx = Interval(jnp.where(is_empty(x), x.lo, nx.lo), jnp.where(is_empty(x), x.hi, nx.hi))
        return nx, x, k + 1

    first = _newton_step(f, df, x0)
    x, _, k = lax.while_loop(cond, body, (first, x0, jnp.int32(1)))
    return x, is_empty(x), k


def horner(coeffs: Interval, t) -> Interval:
    """Interval Horner evaluation of ``c[0] t^k + c[1] t^(k-1) + ... + c[k]`` (numpy's coefficient order).

    Parameters
    ----------
    coeffs : Interval
        Coefficient intervals along the **last** axis, shape ``(..., k + 1)`` (point intervals for exact
        coefficients; intervals for coefficients that were themselves computed with rounding).
    t : Interval or array_like
        Argument(s), broadcast against ``coeffs[..., 0]``.

    Returns
    -------
    Interval
        An enclosure of the polynomial's range over ``t`` (the Horner form's, which is wider than the
        true range for wide ``t``, the dependency problem, and tight for narrow ``t``).
    """
    c = coeffs
    acc = Interval(c.lo[..., 0], c.hi[..., 0])
    t = _as_interval(t)
    for i in range(1, c.lo.shape[-1]):
        acc = add(mul(acc, t), Interval(c.lo[..., i], c.hi[..., i]))
    return acc


def derivative_coeffs(coeffs: Interval) -> Interval:
    """Coefficient intervals of the derivative (same order as :func:`horner`), the integer factors exact."""
    k = coeffs.lo.shape[-1] - 1
    f = jnp.arange(k, 0, -1).astype(coeffs.lo.dtype)
    return mul(Interval(coeffs.lo[..., :-1], coeffs.hi[..., :-1]), point(f))


# --- guaranteed first root along a ray -------------------------------------------------------------

NO_ROOT, CERTIFIED, POSSIBLE, GAVE_UP = 0, 1, 2, 3
_SEARCHING = -1


def first_root(f, df, t_lo, t_hi, *, tol=None, capacity: int = 64, max_steps: int = 400):
    """The first (smallest) zero of ``F`` in ``[t_lo, t_hi]``, enclosed by a certified interval.

    Depth-first branch and bound with interval Newton on a fixed-capacity stack (``lax.while_loop``, so
    it works under ``jit`` and ``vmap``; a vmapped batch of rays loops until its slowest ray is done).
    The stack holds sub-intervals still to examine, leftmost on top. For the popped box ``T`` with
    midpoint ``m``, ``F'`` is enclosed over ``T'``, ``T`` widened by 1/64 of its width on each side
    (epsilon-inflation, clipped to ``[t_lo, t_hi]``), and ``N = m - F(m) / F'(T')``:

    * ``0 ∉ F(T)``, or ``0 ∉ F'(T')`` and ``N ∩ T = ∅``: no zero in ``T`` (a proof), discard it;
    * ``0 ∉ F'(T')`` and ``N ⊆ T'``: ``T'`` holds exactly one zero (Moore's existence test) and, as
      everything left of ``T`` was excluded before, it is the first one: refine ``N ∩ T'`` by Newton
      steps until they stop contracting, then stop with ``CERTIFIED``;
    * ``0 ∉ F'(T')`` otherwise: go on with ``N ∩ T`` if it is under 3/4 of ``T``'s width, else halve it;
    * ``0 ∈ F'(T')`` and ``0 ∉ F(m)``: the extended Newton step is two half-lines whose gap contains
      ``m`` and holds no zero; the (at most two) pieces of ``T`` outside the gap are pushed, left on
      top; ``0 ∈ F(m)``: halve ``T`` at ``m``.

    A simple zero is thus certified after a few dozen steps; a multiple zero (a tangent ray) cannot be
    separated from a near miss by interval evaluation and ends as ``POSSIBLE`` (or ``GAVE_UP``).

    Parameters
    ----------
    f, df : callable
        Interval extensions of ``F(t)`` and ``F'(t)``, ``Interval -> Interval`` (scalar intervals).
        For a ray ``o + t d`` and an implicit surface ``G(p) = 0``, ``F(T) = G(o + T d)`` evaluated in
        interval arithmetic, and ``F'(T) = ∇G(o + T d) · d``.
    t_lo, t_hi : float scalars
        The ray segment to search (``t_lo < t_hi``).
    tol : float, optional
        Width below which an undecided interval is reported as ``POSSIBLE`` (a tangency or a
        cluster of zeros that interval arithmetic cannot separate). Default ``sqrt(eps) · max(1, |t|)``
        (a tangency makes the search cost grow as the tolerance shrinks; certified zeros are refined to
        a few ulps whatever ``tol`` is).
    capacity : int
        Stack size. A full stack ends the search with ``GAVE_UP`` (never silently).
    max_steps : int or int scalar array
        Cap on the loop's iterations (``GAVE_UP`` when reached); a traced value is fine (no recompile).
        A multiple zero (a tangent ray) costs many steps: interval evaluation cannot exclude the boxes
        next to it until they are very small.

    Returns
    -------
    root : Interval
        The enclosure (NaN for ``NO_ROOT``; the undecided interval for ``POSSIBLE``).
    status : int32
        ``NO_ROOT`` (0): proved, no zero in ``[t_lo, t_hi]``. ``CERTIFIED`` (1): ``root`` contains exactly
        one zero and no zero lies to its left. ``POSSIBLE`` (2): no zero to the left of ``root``, and
        ``root`` may or may not contain one. ``GAVE_UP`` (3): capacity or step limit reached.
    """
    t_lo, t_hi = jnp.asarray(t_lo), jnp.asarray(t_hi)
    dt = jnp.result_type(t_lo, t_hi, float)
    t_lo, t_hi = t_lo.astype(dt), t_hi.astype(dt)
    if is_concrete(t_lo, t_hi) and not bool(np.all(np.asarray(t_lo) < np.asarray(t_hi))):
        raise ValueError(f"first_root: need t_lo < t_hi, got {t_lo} and {t_hi}")
    eps = jnp.finfo(dt).eps
    if tol is None:
        tol = jnp.sqrt(eps) * jnp.maximum(1.0, jnp.maximum(jnp.abs(t_lo), jnp.abs(t_hi)))
    tol = jnp.asarray(tol, dt)
    max_steps = jnp.asarray(max_steps, jnp.int32)
    stack_lo = jnp.zeros(capacity, dt).at[0].set(t_lo)
    stack_hi = jnp.zeros(capacity, dt).at[0].set(t_hi)
    nan = jnp.asarray(jnp.nan, dt)
    zero = jnp.zeros((), dt)

    def cond(s):
        return (s["status"] == _SEARCHING) & (s["steps"] < max_steps)

    inf = jnp.asarray(jnp.inf, dt)
    slots = jnp.arange(capacity, dtype=jnp.int32)

    def body(s):
        n = s["n"] - 1  # pop the top (leftmost) box
        x = Interval(s["lo"][n], s["hi"][n])
        fx, fm, m = _f_at_box_and_midpoint(f, x)
        # epsilon-inflation: F' is enclosed over T' ⊇ T (1/64 wider each side, inside [t_lo, t_hi]), so the
        # existence test N(T') ⊆ T' also certifies a zero sitting on an endpoint of T (a split point)
        delta = (x.hi - x.lo) * (1.0 / 64)
        xi = Interval(jnp.maximum(x.lo - delta, t_lo), jnp.minimum(x.hi + delta, t_hi))
        dx = df(xi)
        nimg = sub(m, div(fm, dx))
        nx = intersect(x, nimg)
        dx_ok = (dx.lo > 0) | (dx.hi < 0)
        use_n = dx_ok & ~is_empty(nx)
        y = Interval(jnp.where(use_n, nx.lo, x.lo), jnp.where(use_n, nx.hi, x.hi))
        cert = s["cert"]
        # 0 ∈ F'(T) and 0 ∉ F(m): the extended Newton step m - F(m) / F'(T) is two half-lines; the gap
        # between them contains m and is proved free of zeros. L = [T.lo, left_hi], R = [right_lo, T.hi].
        q = sub(Interval(m.lo[None], m.hi[None]),
                div(Interval(fm.lo[None], fm.hi[None]), point(jnp.stack([dx.lo, dx.hi]))))
        qc, qd = Interval(q.lo[0], q.hi[0]), Interval(q.lo[1], q.hi[1])  # m - F(m)/c, m - F(m)/d
        fm_pos, fm_neg, c_neg, d_pos = fm.lo > 0, fm.hi < 0, dx.lo < 0, dx.hi > 0
        left_hi = jnp.where(fm_pos, jnp.where(d_pos, qd.hi, -inf), jnp.where(fm_neg, jnp.where(c_neg, qc.hi, -inf), m.lo))
        right_lo = jnp.where(fm_pos, jnp.where(c_neg, qc.lo, inf), jnp.where(fm_neg, jnp.where(d_pos, qd.lo, inf), m.lo))
        bad = jnp.isnan(left_hi) | jnp.isnan(right_lo) | is_empty(dx) | is_empty(fm)  # fall back to bisection
        left_hi, right_lo = jnp.where(bad, m.lo, left_hi), jnp.where(bad, m.lo, right_lo)
        # when 0 ∉ F'(T) and Newton does not contract enough: bisect the Newton image y
        ym = midpoint(y)
        left_hi, right_lo = jnp.where(dx_ok, ym, left_hi), jnp.where(dx_ok, ym, right_lo)
        L = Interval(y.lo, jnp.minimum(left_hi, y.hi))
        R = Interval(jnp.maximum(right_lo, y.lo), y.hi)
        has_l, has_r = left_hi >= y.lo, right_lo <= y.hi
        # search mode
        discard = (contains(fx, zero) == FALSE) | (dx_ok & is_empty(nx)) | (~dx_ok & ~has_l & ~has_r)
        unique = ~cert & ~discard & dx_ok & (nimg.lo >= xi.lo) & (nimg.hi <= xi.hi)
        # T' holds exactly one zero, and none lies left of T (proved before): it is the first zero; keep N ∩ T'
        y = Interval(jnp.where(unique, jnp.maximum(nimg.lo, xi.lo), y.lo), jnp.where(unique, jnp.minimum(nimg.hi, xi.hi), y.hi))
        small = ~discard & ~unique & (width(y) <= tol)
        act = ~discard & ~unique & ~small
        newton_again = act & use_n & (width(y) < 0.75 * width(x))  # Newton contracts: keep y, one box
        two = act & ~newton_again & has_l & has_r
        # refinement mode (the box holds exactly one zero): Newton until it no longer contracts
        progress = use_n & (width(y) < 0.75 * width(x))
        one_y = jnp.where(cert, progress, unique | newton_again)
        one_side = act & ~newton_again & ~two  # exactly one of L, R survives
        k = jnp.where(one_y | (~cert & one_side), 1, jnp.where(~cert & two, 2, 0)).astype(jnp.int32)
        # the deeper slot gets y, R (when two) or the one surviving piece; the top slot gets L
        a_lo = jnp.where(one_y, y.lo, jnp.where(two | has_r & ~has_l, R.lo, L.lo))
        a_hi = jnp.where(one_y, y.hi, jnp.where(two | has_r & ~has_l, R.hi, L.hi))
        full = n + k > capacity
        top = jnp.minimum(n + 1, capacity - 1)
        lo, hi = s["lo"], s["hi"]
        keep = (k > 0) & ~full
        at_n, at_top = keep & (slots == n), keep & (k == 2) & (slots == top)  # elementwise, no scatter
        lo = jnp.where(at_n, a_lo, jnp.where(at_top, L.lo, lo))
        hi = jnp.where(at_n, a_hi, jnp.where(at_top, L.hi, hi))
        new_n = jnp.where(full, n + 1, n + k)
        searching = jnp.int32(_SEARCHING)
        status_search = jnp.where(small, POSSIBLE, jnp.where(full, GAVE_UP, jnp.where(discard & (n == 0), NO_ROOT, searching)))
        status = jnp.where(cert, jnp.where(progress, searching, CERTIFIED), status_search).astype(jnp.int32)
        done_root = (cert & ~progress) | (~cert & small)
        return dict(lo=lo, hi=hi, n=new_n, status=status, steps=s["steps"] + 1, cert=cert | unique,
                    root_lo=jnp.where(done_root, y.lo, s["root_lo"]), root_hi=jnp.where(done_root, y.hi, s["root_hi"]))

    s0 = dict(lo=stack_lo, hi=stack_hi, n=jnp.int32(1), status=jnp.int32(_SEARCHING), steps=jnp.int32(0),
              cert=jnp.asarray(False), root_lo=nan, root_hi=nan)
    s = lax.while_loop(cond, body, s0)
    status = jnp.where(s["status"] == _SEARCHING, GAVE_UP, s["status"]).astype(jnp.int32)
    root = _empty_if(Interval(s["root_lo"], s["root_hi"]), (status == NO_ROOT) | (status == GAVE_UP))
    return root, status
