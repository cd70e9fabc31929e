"""Branch-free, modulo-free cyclic sequences on integer registers (Paeth, GG III, II.5, pp. 67-76).

Every generator here is a *register machine*: a tuple of integer registers, a step made of one to four
two-operand instructions (``r ^= s``, ``r += s``, ``r += ~s``, ``r &= 15``), and no branch or modulo. The step is
run with :func:`jax.lax.scan`, so a whole sequence is one jitted call, and the registers are JAX integers, which
wrap like two's-complement C (``int8`` wraps at 127 -> -128); the periods below survive that wrapping.

Convention: a generator returns the states *at the top of the loop*, the initial state first, as the gem's
tables list them (``a: [v1 v2 ...]``). The states after the first ``n`` steps are ``orbit(n + 1)[1:]``.

* N = 2: :func:`two_cycle` (Eq. (2.2), as corrected by the official errata: ``a := c - a``).
* N = 3: :func:`trigger3` (two xor registers), :func:`xor_cycle3` (three values in three registers, three xors),
  :func:`xor_cycle123` (the two-register variant giving 1, 2, 3).
* N = 3, 4, 6: :func:`shear_orbit`, the product of an x shear and a y shear with trace ``m``
  (:func:`shear_matrix`); :func:`quarter_turn`, the three-shear 90-degree turn; :func:`hex_cycle`, Eq. (6.2) with
  its offset ``c``; :func:`trigger6` and :func:`cycle_values` (six arbitrary values through a 7-entry table).
* N = 7: :func:`gf2_cycle7`, three xor shears over GF(2)^3. N = 24: :func:`cycle24`, Eq. (24.1).
* :func:`trigger` builds a 1-in-N (or k-in-N) trigger mask from register tests only.
* Theory: :func:`matrix_order` (exact integer powers) and :func:`finite_orders` (the crystallographic
  restriction by exhaustive enumeration of small integer 2x2 matrices, vectorised in one call).

Errors and ``jit``: the public functions check their arguments on the host and raise ``ValueError`` for a
negative or non-integer ``n``, non-integer registers (floats go in as bit patterns), register shapes that do not
broadcast, a non-integer trace ``m`` or sign, and (for concrete inputs) starts outside a cycle's domain. ``n``,
``m``, ``sign``, ``N`` and ``pattern`` are static: they must be Python integers / strings even inside ``jax.jit``.
The registers (and offsets ``c``) may be traced; then the value checks are skipped, and what bad values do is
said in each docstring (the arithmetic wraps, so it never produces NaN). Every function vmaps over its registers.

References: A. W. Paeth, "Fast generation of cyclic sequences", Graphics Gems III (1992), II.5, pp. 67-76.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from gems._validate import check_values

__all__ = [
    "orbit",
    "two_cycle",
    "trigger3",
    "xor_cycle3",
    "xor_cycle123",
    "shear_matrix",
    "shear_orbit",
    "quarter_turn",
    "hex_cycle",
    "trigger6",
    "cycle_values",
    "gf2_cycle7",
    "cycle24",
    "trigger",
    "TRIGGER_TESTS",
    "matrix_order",
    "finite_orders",
]


def _check_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n (the number of states) must be a non-negative Python int, got {n!r}")
    return int(n)


def _check_int(x, name: str) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
        raise ValueError(f"{name} must be a Python int (static), got {x!r}")
    return int(x)


def _int_registers(*regs, dtype=None):
    """Registers as JAX integer arrays of one dtype and one (broadcast) shape.

    Floats are rejected (pass their bit pattern); shapes that do not broadcast raise ``ValueError``.
    """
    arrs = []
    for r in regs:
        a = jnp.asarray(r)
        if not jnp.issubdtype(a.dtype, jnp.integer):
            raise ValueError(
                f"registers must be integers, got dtype {a.dtype}; pass floats as bit patterns "
                "(jax.lax.bitcast_convert_type(x, jnp.int32))"
            )
        arrs.append(a if dtype is None else jnp.asarray(r, dtype))
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrs))
    except ValueError:
        raise ValueError(
            f"registers must have one shape (or broadcast to one), got shapes {[tuple(a.shape) for a in arrs]}"
        ) from None
    dt = jnp.result_type(*arrs)
    return tuple(jnp.broadcast_to(a.astype(dt), shape) for a in arrs)


def orbit(step, init, n: int):
    """States ``s_0, ..., s_{n-1}`` of the register machine ``s_{k+1} = step(s_k)``.

    Parameters
    ----------
    step : callable
        Maps a tuple of registers to a tuple of registers of the same shapes and dtypes.
    init : tuple of arrays
        The initial registers, any shapes (a batch of machines runs in parallel).
    n : int
        Number of states returned (static).

    Returns
    -------
    tuple of arrays
        One array per register, shape ``(n, *register.shape)``; entry 0 is ``init``.
    """
    n = _check_n(n)

    def body(s, _):
        return step(s), s

    _, states = lax.scan(body, tuple(init), None, length=n)
    return states


# ---------------------------------------------------------------- N = 2 and N = 3


@partial(jax.jit, static_argnames=("n", "printed"))
def _two_cycle(v1, v2, n, printed):
    c = v1 + v2
    step = (lambda s: (s[0] - c,)) if printed else (lambda s: (c - s[0],))
    return orbit(step, (v1,), n)[0]


def two_cycle(v1, v2, n: int, *, printed: bool = False):
    """Alternate ``v1, v2, v1, ...`` with one register and one subtraction (Eq. (2.2), GG III p. 67).

    ``a := c - a`` with the constant ``c = v1 + v2`` (the errata's correction). ``printed=True`` runs the
    equation as the book's text prints it, ``a := a - c``, which does not cycle: ``v1, -v2, -v1 - 2 v2, ...``.

    Parameters
    ----------
    v1, v2 : int arrays of one shape
    n : int
        Number of values.

    Returns
    -------
    array, shape ``(n, *v1.shape)``, the dtype of the registers (wrapping arithmetic).
    """
    v1, v2 = _int_registers(v1, v2)
    return _two_cycle(v1, v2, _check_n(n), bool(printed))


@partial(jax.jit, static_argnames=("n",))
def trigger3(n: int):
    """The two-register threefold trigger (GG III p. 68): ``r1 ^= r2; r2 ^= r1`` from ``(r1, r2) = (0, 1)``.

    Returns the states ``(r1, r2)`` as an ``(n, 2)`` int32 array: (0, 1), (1, 0), (1, 1), (0, 1), ... A register
    is zero once in every three steps; the book's columns r1: [1 1 0], r2: [0 1 1] are the states after steps
    1, 2, 3.
    """
    step = lambda s: (s[0] ^ s[1], s[1] ^ (s[0] ^ s[1]))
    r1, r2 = orbit(step, (jnp.int32(0), jnp.int32(1)), n)
    return jnp.stack([r1, r2], axis=-1)


@partial(jax.jit, static_argnames=("n",))
def _xor_cycle3(c1, c2, c3, n):
    def step(s):
        a, b, c = s
        a = a ^ b
        b = b ^ c
        b = b ^ a
        return a, b, c

    return orbit(step, (c1, c1 ^ c2, c1 ^ c2 ^ c3), n)[0]


def xor_cycle3(c1, c2, c3, n: int):
    """Cycle three run-time values in three registers with three xors (GG III p. 69, Eq. (3.3)).

    ``a = c1, b = c1 ^ c2, c = c1 ^ c2 ^ c3``; step ``a ^= b; b ^= c; b ^= a``; register ``c`` is never written.

    Parameters
    ----------
    c1, c2, c3 : integer arrays of one shape (any integer dtype; floats go in as their bit patterns, see the
        notebook: xor works on any 32-bit payload, arithmetic would not)
    n : int

    Returns
    -------
    array, shape ``(n, *c1.shape)``: ``c1, c2, c3, c1, ...``
    """
    c1, c2, c3 = _int_registers(c1, c2, c3)
    return _xor_cycle3(c1, c2, c3, _check_n(n))


@partial(jax.jit, static_argnames=("n",))
def xor_cycle123(n: int):
    """The two-register cycle 1, 2, 3 (the companion C code's variant): ``t2 ^= t1; t1 ^= t2`` from (3, 1).

    Returns ``t1`` after each of ``n`` steps, an ``(n,)`` int32 array ``1, 2, 3, 1, ...``.
    """
    step = lambda s: (s[0] ^ (s[1] ^ s[0]), s[1] ^ s[0])
    t1, _ = orbit(step, (jnp.int32(3), jnp.int32(1)), n + 1)
    return t1[1:]


# ---------------------------------------------------------------- N = 3, 4, 6: shears


def shear_matrix(m: int, sign: int = 1) -> np.ndarray:
    """The gem's product of a y shear and an x shear, ``[[±1, 1], [±m - 2, m ∓ 1]]`` (GG III p. 71).

    It is ``Y @ X`` with ``X = [[±1, 1], [0, 1]]`` (applied first: ``x := ±x + y``) and
    ``Y = [[1, 0], [m ∓ 2, ±1]]`` (then ``y := (m ∓ 2) x ± y``). Its trace is ``m`` and its determinant 1, so its
    eigenvalues are ``(m ± sqrt(m^2 - 4)) / 2``: primitive N-th roots of unity for
    ``(m, N) = (-1, 3), (0, 4), (1, 6)``, and ``(2, 1)``, ``(-2, 2)`` give the (non-diagonalisable, except for
    the sign) parabolic cases.

    Returns a ``(2, 2)`` int64 NumPy array (exact).
    """
    m = _check_int(m, "m")
    if isinstance(sign, bool) or sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    return np.array([[sign, 1], [sign * m - 2, m - sign]], dtype=np.int64)


@partial(jax.jit, static_argnames=("n", "m", "sign"))
def _shear_orbit(x0, y0, c, n, m, sign):
    k = m - 2 * sign

    def step(s):
        x, y = s
        x = sign * x + y
        y = k * x + sign * y + c
        return x, y

    return jnp.stack(orbit(step, (x0, y0), n), axis=-1)


def shear_orbit(m: int, sign: int, x0, y0, n: int, c=0):
    """Orbit of the two-shear map of :func:`shear_matrix`: ``x := ±x + y; y := (m ∓ 2) x ± y + c``.

    Parameters
    ----------
    m : int
        The trace: -1, 0, 1 give periods 3, 4, 6 (for ``sign = 1``; ``sign = -1`` too).
    sign : +1 or -1
    x0, y0 : integer arrays of one shape (the start; a batch runs in parallel)
    n : int
    c : int or integer array broadcasting with ``x0``
        An offset added to ``y`` at each step (the gem's hexagon offset, GG III p. 72); it moves the centre of
        the orbit and keeps the period. ``m``, ``sign`` and ``n`` are static; ``x0, y0, c`` may be traced.

    Returns
    -------
    array, shape ``(n, *x0.shape, 2)``: the states ``(x, y)``, the start first. Wrapping integer arithmetic.
    """
    m = _check_int(m, "m")
    if isinstance(sign, bool) or sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    x0, y0, c = _int_registers(x0, y0, c)
    return _shear_orbit(x0, y0, c, _check_n(n), m, int(sign))


@partial(jax.jit, static_argnames=("n", "printed"))
def _quarter_turn(x0, y0, n, printed):
    s = -1 if printed else 1  # printed: x -= y; y += x; x -= y, the counter-clockwise turn the book prints

    def step(st):
        x, y = st
        x = x + s * y
        y = y - s * x
        x = x + s * y
        return x, y

    return jnp.stack(orbit(step, (x0, y0), n), axis=-1)


def quarter_turn(x0, y0, n: int, *, clockwise: bool = True):
    """Exact 90-degree turns of lattice points by three unit shears (GG III p. 71).

    ``x += y; y -= x; x += y`` is ``[[1, 1], [0, 1]] [[1, 0], [-1, 1]] [[1, 1], [0, 1]] = [[0, 1], [-1, 0]]``,
    ``(x, y) -> (y, -x)`` (clockwise). ``clockwise=False`` runs ``x -= y; y += x; x -= y``, the turn
    ``[[0, -1], [1, 0]]`` that the book prints for the first product (its sign slip, see the chapter's Errata).

    Returns an array of shape ``(n, *x0.shape, 2)``, the start first.
    """
    x0, y0 = _int_registers(x0, y0)
    return _quarter_turn(x0, y0, _check_n(n), not clockwise)


@partial(jax.jit, static_argnames=("n",))
def _hex_cycle(a0, b0, c, n):
    def step(s):
        a, b = s
        a = a + b
        b = b + jnp.bitwise_not(a) + (c + 1)  # c = -1: b += ~a, one instruction (~a = -a - 1)
        return a, b

    return jnp.stack(orbit(step, (a0, b0), n), axis=-1)


def hex_cycle(n: int, a0=1, b0=1, c=-1, dtype=jnp.int32):
    """The sixfold cycle of Eq. (6.2) (GG III p. 72): ``a := a + b; b := b + not(a)`` from ``a = b = 1``.

    With a general offset ``c``: ``b := b - a + c`` (``c = -1`` is the gem's ``b += ~a``). The map is the trace-1
    shear product plus a translation; it fixes ``(c, 0)`` and every other state has period 6 over the integers.
    In a wrapping ``dtype`` such as ``int8`` the period divides 6 as well (the linear part satisfies
    ``I + A + ... + A^5 = 0`` exactly).

    ``a0, b0, c`` broadcast together (a batch of starts and offsets), may be traced, and are cast to ``dtype``
    (a signed integer type: the default ``c = -1`` does not fit an unsigned one). In ``a`` the sequence is
    ``a, a + b, c + b, 2c - a, 2c - a - b, c - b``: with ``a, b > 0`` it stays positive exactly when
    ``2c > a + b`` *and* ``b < c`` (the gem, p. 72, omits the second condition).

    Returns an ``(n, *shape, 2)`` array of states ``(a, b)``; from (1, 1): a = 1 2 0 -3 -4 -2, b = 1 -2 -3 -1 2 3.
    """
    a0, b0, c = _int_registers(a0, b0, c, dtype=dtype)
    return _hex_cycle(a0, b0, c, _check_n(n))


@partial(jax.jit, static_argnames=("n",))
def trigger6(n: int):
    """The sixfold trigger registers of the companion C code: ``t1 += t2; t2 += ~t1`` from ``(-1, 1)``.

    Returns the ``(n, 2)`` int32 states *after* each step: (0, 0), (0, -1), (-1, -1), (-2, 0), (-2, 1),
    (-1, 1), ... (the hexagon of Eq. (6.2) with start a = b = 0, shifted by one step). The six states are
    distinct, so any 1-in-6 phase is one equality test; :data:`TRIGGER_TESTS` lists the single-comparison tests.
    """
    step = lambda s: (s[0] + s[1], s[1] + jnp.bitwise_not(s[0] + s[1]))
    t1, t2 = orbit(step, (jnp.int32(-1), jnp.int32(1)), n + 1)
    return jnp.stack([t1[1:], t2[1:]], axis=-1)


@partial(jax.jit, static_argnames=("n",))
def _cycle_values(table, n):
    def step(s):
        t2, t3 = s
        t2 = t2 + t3
        t3 = t3 + jnp.bitwise_not(t2)
        return t2, t3

    _, t3 = orbit(step, (jnp.int32(1), jnp.int32(1)), n + 1)
    return table[t3[1:] + 3]


#: where each of the six values sits in the 7-entry table, offset 3 (index -3 .. 3): the sequence of t3.
_HEX_SLOTS = np.array([-2, -3, -1, 2, 3, 1]) + 3


def cycle_values(values, n: int):
    """Cycle six arbitrary values (any shape) branch-free: a hexagon counter addresses a 7-entry table.

    The registers ``t2 = t3 = 1`` step as ``t2 += t3; t3 += ~t2``; ``t3`` runs -2, -3, -1, 2, 3, 1, so a table
    of 7 entries with offset 3 holding ``values`` in those slots (entry 0 unused) yields ``values[i % 6]`` at
    step ``i`` without a modulo (the companion C code's ``cycl6``; GG III p. 70, "arrays of length seven").

    Parameters
    ----------
    values : array, shape ``(6, ...)``
    n : int

    Returns
    -------
    array, shape ``(n, ...)``: ``values[0], values[1], ..., values[5], values[0], ...``
    """
    values = jnp.asarray(values)
    if values.ndim < 1 or values.shape[0] != 6:
        raise ValueError(f"values must have shape (6, ...), got {tuple(values.shape)}")
    table = jnp.zeros((7,) + values.shape[1:], values.dtype).at[_HEX_SLOTS].set(values)
    return _cycle_values(table, _check_n(n))


# ---------------------------------------------------------------- N = 7 and N = 24


@partial(jax.jit, static_argnames=("n", "printed"))
def _gf2_cycle7(a0, b0, c0, n, printed):
    def step(s):
        a, b, c = s
        if printed:  # the four lines as the text prints them
            b = b ^ a
            c = c ^ b
            a = a ^ c
            c = c ^ b
        else:
            a = a ^ b
            b = b ^ c
            c = c ^ a
        return a, b, c

    return jnp.stack(orbit(step, (a0, b0, c0), n), axis=-1)


def gf2_cycle7(a, b, c, n: int, *, printed: bool = False):
    """The cycle by seven (GG III p. 73): ``a ^= b; b ^= c; c ^= a``, three xor shears over GF(2)^3.

    From independent ``a, b, c`` the states run through the 7 non-zero xor combinations of the three, in the
    order of the gem's table. ``printed=True`` runs the four lines the text prints instead
    (``b ^= a; c ^= b; a ^= c; c ^= b``), which have period 3.

    Returns an ``(n, *a.shape, 3)`` array of states ``(a, b, c)``, the start first.
    """
    a, b, c = _int_registers(a, b, c)
    return _gf2_cycle7(a, b, c, _check_n(n), bool(printed))


@partial(jax.jit, static_argnames=("n",))
def _cycle24(a0, b0, n):
    def step(s):
        a, b = s
        a = (a - b) & 15
        b = b ^ a
        return a, b

    return jnp.stack(orbit(step, (a0, b0), n), axis=-1)


def cycle24(n: int, a0=4, b0=3):
    """The 24-cycle of Eq. (24.1) (GG III p. 75): ``a := (a - b) & 15; b := b xor a`` from ``(4, 3)``.

    Returns the ``(n, *shape, 2)`` states ``(a, b)`` (the registers' integer dtype, int32 for Python ints), the
    start first. The tests ``b = 1``, ``a = 4``, ``b = 7``, ``b = 12`` fire 1, 2, 3 and 4 times in 24 steps and
    never together. The step is a bijection of the 16 x 16 states ``0 <= a, b <= 15``; starts outside raise
    ``ValueError`` (concrete inputs) and, traced, leave that domain (``b`` is never masked): other periods.
    """
    a0, b0 = _int_registers(a0, b0)
    for name, v in (("a0", a0), ("b0", b0)):
        check_values(lambda x: (x >= 0) & (x <= 15), v, f"{name} must lie in [0, 15] (4-bit registers)")
    return _cycle24(a0, b0, _check_n(n))


# ---------------------------------------------------------------- triggers

#: Single-comparison trigger tests on the registers after each step: {N: {pattern: test(state) -> bool}}.
#: N = 2 uses ``trig2`` (``t = not t`` from 0), N = 3 :func:`trigger3` shifted to the companion code's phase,
#: N = 6 :func:`trigger6`. Pattern character i is 1 when the trigger fires at step i (i counted from 0).
TRIGGER_TESTS = {
    2: {"01": lambda t: t == 0, "10": lambda t: t != 0},
    3: {
        "100": lambda r1, r2: r1 == 0,
        "010": lambda r1, r2: r2 == 0,
        "001": lambda r1, r2: r1 == r2,
        "110": lambda r1, r2: r1 != r2,
        "011": lambda r1, r2: r1 != 0,
        "101": lambda r1, r2: r2 != 0,
    },
    6: {
        "100000": lambda t1, t2: (t1 == 0) & (t2 == 0),
        "100100": lambda t1, t2: t2 == 0,
        "101000": lambda t1, t2: t1 == t2,
        "110000": lambda t1, t2: t1 == 0,
        "110100": lambda t1, t2: (t1 == 0) | (t2 == 0),
        "010111": lambda t1, t2: t1 != t2,
        "011111": lambda t1, t2: (t1 != 0) | (t2 != 0),
    },
}


@partial(jax.jit, static_argnames=("n",))
def _trig2(n):
    t, = orbit(lambda s: (jnp.logical_not(s[0]).astype(jnp.int32),), (jnp.int32(0),), n + 1)
    return t[1:]


@partial(jax.jit, static_argnames=("n",))
def _trig3_states(n):
    # the companion code's phase: t1 = t2 = 1, step t1 ^= t2; t2 ^= t1; states after each step
    step = lambda s: (s[0] ^ s[1], s[1] ^ (s[0] ^ s[1]))
    r1, r2 = orbit(step, (jnp.int32(1), jnp.int32(1)), n + 1)
    return r1[1:], r2[1:]


def trigger(N: int, pattern: str, n: int):
    """A boolean mask of ``n`` steps that fires where ``pattern[i % N] == "1"``, computed without a modulo.

    Parameters
    ----------
    N : 2, 3 or 6
        The counter: a toggle, the xor trigger, or the hexagon trigger.
    pattern : str of N characters '0'/'1'
        Patterns in :data:`TRIGGER_TESTS` use one comparison of the registers; any other pattern is the *or*
        of equality tests against the (distinct) register states of its phases.
    n : int

    Returns
    -------
    bool array of shape ``(n,)``.
    """
    if N not in (2, 3, 6):
        raise ValueError(f"N must be 2, 3 or 6 (the gem's trigger counters), got {N!r}")
    if not isinstance(pattern, str) or len(pattern) != N or set(pattern) - {"0", "1"}:
        raise ValueError(f"pattern must be a string of {N} characters 0/1, got {pattern!r}")
    n = _check_n(n)
    if N == 2:
        regs = (_trig2(n),)
        period = (_trig2(2),)
    elif N == 3:
        regs = _trig3_states(n)
        period = _trig3_states(3)
    else:
        st = trigger6(n)
        regs = (st[:, 0], st[:, 1])
        p = trigger6(6)
        period = (p[:, 0], p[:, 1])
    test = TRIGGER_TESTS[N].get(pattern)
    if test is not None:
        return jnp.asarray(test(*regs))
    fire = jnp.zeros(n, bool)
    for i, ch in enumerate(pattern):
        if ch == "1":
            hit = jnp.ones(n, bool)
            for r, pr in zip(regs, period):
                hit = hit & (r == pr[i])
            fire = fire | hit
    return fire


# ---------------------------------------------------------------- theory: orders of integer matrices


def matrix_order(M, max_order: int = 24) -> int:
    """The least ``N >= 1`` with ``M^N = I`` for an integer square matrix, by exact integer powers; 0 if none
    up to ``max_order``.

    Uses Python integers (no overflow). Raises ``ValueError`` for a non-square or non-integer matrix.
    """
    max_order = _check_int(max_order, "max_order")
    if max_order < 1:
        raise ValueError(f"max_order must be >= 1, got {max_order}")
    A = np.asarray(M)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"M must be a square matrix, got shape {A.shape}")
    if not np.issubdtype(A.dtype, np.integer):
        raise ValueError(f"M must have an integer dtype, got {A.dtype}")
    A = A.astype(object)
    eye = np.eye(A.shape[0], dtype=object)
    P = A.copy()
    for k in range(1, max_order + 1):
        if (P == eye).all():
            return k
        P = P.dot(A)
    return 0


@partial(jax.jit, static_argnames=("bound", "max_order"))
def _finite_orders(bound, max_order):
    r = jnp.arange(-bound, bound + 1, dtype=jnp.int32)
    g = jnp.stack(jnp.meshgrid(r, r, r, r, indexing="ij"), -1).reshape(-1, 2, 2)
    eye = jnp.eye(2, dtype=jnp.int32)

    def body(carry, k):
        P, order = carry
        hit = jnp.all(P == eye, axis=(1, 2)) & (order == 0)
        order = jnp.where(hit, k, order)
        # entries of a finite-order matrix stay small; others may wrap, but they never hit I by accident
        # before max_order (checked against exact powers in the tests)
        return (P @ g, order), None

    (P, order), _ = lax.scan(body, (g, jnp.zeros(g.shape[0], jnp.int32)), jnp.arange(1, max_order + 1))
    return g, order


def finite_orders(bound: int = 3, max_order: int = 24):
    """Every 2x2 integer matrix with entries in ``[-bound, bound]`` and its order (the least N with M^N = I).

    One vectorised jitted call: ``(2 bound + 1)^4`` matrices, powers up to ``max_order`` by ``lax.scan``.

    Returns
    -------
    matrices : int32 array ``(K, 2, 2)``
    order : int32 array ``(K,)``, 0 where no power up to ``max_order`` is the identity.

    The crystallographic restriction says the non-zero orders are only 1, 2, 3, 4 and 6.
    """
    bound = _check_int(bound, "bound")
    if not 1 <= bound <= 6:
        raise ValueError(f"bound must be an int in [1, 6], got {bound!r}")
    max_order = _check_int(max_order, "max_order")
    if not 1 <= max_order <= 60:
        raise ValueError(f"max_order must be an int in [1, 60], got {max_order!r}")
    return _finite_orders(bound, max_order)
