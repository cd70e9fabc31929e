"""Bézier curves that pass through given points: the interpolating control polygon (GG III.7).

A Bézier curve of degree ``k`` with control points ``P_0 … P_k`` is

    B(t) = Σ_i P_i B_i^k(t),    B_i^k(t) = C(k, i) t^i (1 - t)^(k - i),    0 ≤ t ≤ 1.

It passes through ``P_0`` and ``P_k`` only; to make it pass through ``k + 1`` given points ``V_j`` at
parameters ``t_j`` one solves the linear system ``M P = V`` with ``M_ji = B_i^k(t_j)`` (the
Bernstein–Vandermonde matrix). Elber's observation (GG III.7, p. 135) is that for the fixed,
equally spaced nodes ``t_j = j / k`` the matrix ``M`` does not depend on the data, its entries are
rationals ``C(k, i) (k - j)^(k - i) j^i / k^k``, and so ``M⁻¹`` can be tabulated once, exactly, as
integers over a common row denominator: interpolation is then one matrix product, ``P = M⁻¹ V``.

This module provides

* the Bernstein basis and the matrix ``M`` for any nodes (:func:`bernstein_basis`,
  :func:`bernstein_matrix`, :func:`equispaced_nodes`, :func:`chebyshev_nodes`);
* the exact inverse in rational arithmetic (:func:`exact_inverse`) and in the layout of the
  gem's C tables (:func:`integer_table`: per row, the common denominator then the numerators);
* the interpolating control polygon (:func:`interpolating_control_points`): the exact table for the
  gem's nodes (up to degree :data:`MAX_TABLE_DEGREE`, with its error bound :func:`table_error_bound`), a
  linear solve for any other nodes, with the condition number of that solve (:func:`condition_number`), and a
  warning (:class:`IllConditionedWarning`) on either path when the working precision cannot deliver;
* evaluation by de Casteljau's algorithm (:func:`de_casteljau`), the derivative curve
  (:func:`hodograph`) and the two steps in one (:func:`interpolate`).

Every array function is jit-able, vmap-able and differentiable, in float32 and float64 (float16, bfloat16
and bool arrays are refused with ``ValueError``). Points
have shape ``(..., k + 1, d)``; a 1-D array ``(k + 1,)`` is one scalar curve (``d = 1`` without the
axis), and the results then have no coordinate axis either. The rational functions
(:func:`exact_inverse`, :func:`integer_table`) are plain Python (cached) and are not traced.

References: Elber, "Interpolation using Bézier curves", GG III.7 (pp. 133–136); Goldman, "Some
properties of Bézier curves", Graphics Gems (1990), pp. 587–593; the gem's C code ``bzrinter.c``.
"""

from __future__ import annotations

import functools
import math
import operator
import warnings
from collections.abc import Sequence
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_integer, check_trailing_shape, is_concrete

__all__ = [
    "IllConditionedWarning",
    "bernstein_basis",
    "bernstein_matrix",
    "equispaced_nodes",
    "chebyshev_nodes",
    "exact_inverse",
    "integer_table",
    "inverse_matrix",
    "interpolating_control_points",
    "condition_number",
    "table_error_bound",
    "de_casteljau",
    "hodograph",
    "interpolate",
]


def _degree(k, name: str = "k") -> int:
    """``k`` as a Python ``int``: a Python or NumPy integer (or a 0-d integer array), never a float or a bool."""
    if isinstance(k, (bool, np.bool_)) or (hasattr(k, "dtype") and not jnp.issubdtype(k.dtype, jnp.integer)):
        raise ValueError(f"{name} (the degree) must be an integer, got {k!r}")
    if hasattr(k, "dtype") and np.ndim(k) != 0:
        raise ValueError(f"{name} must be a scalar integer, got shape {np.shape(k)}")
    if hasattr(k, "dtype"):
        check_integer(k, name)  # an integer tracer cannot fix a shape
    try:
        k = operator.index(k)
    except TypeError as err:
        raise ValueError(f"{name} (the degree) must be an integer, got {k!r}") from err
    if k < 1:
        raise ValueError(f"{name} (the degree) must be >= 1, got {k}")
    return k


class IllConditionedWarning(UserWarning):
    """The interpolation system ``M(nodes) P = V`` is too ill-conditioned for the working precision.

    Raised (as a warning) by :func:`interpolating_control_points` when it is called eagerly with explicit
    nodes and ``condition_number(nodes) * eps > WARN_RELATIVE_ERROR`` (typically because two nodes nearly
    coincide), and on the table path (the gem's nodes) when ``table_error_bound(k, dtype) > WARN_RELATIVE_ERROR``
    (degree 14 and up in float32, 34 and up in float64): the computed control points may then be wrong in their
    second significant digit or worse, relative to the size of the data.
    Turn it into an error with ``warnings.simplefilter("error", IllConditionedWarning)``.
    """


#: :func:`interpolating_control_points` warns when ``cond_2(M) * eps`` (the bound on the relative error
#: of the solve) or, on the table path, ``eps ||M⁻¹||_∞`` (:func:`table_error_bound`) exceeds this.
WARN_RELATIVE_ERROR = 1e-2


def _float(x, name: str) -> jax.Array:
    """``x`` as a float32 or float64 array (integers promoted); bools and narrower floats are refused.

    float16 and bfloat16 are refused because the tables and the de Casteljau triangle need more than their 3
    or 2 significant digits: already at degree 12 bfloat16 turns the constant data ``V = 1`` into control
    points between -16 and 28, and float16 overflows to NaN at degree 16.
    """
    if jnp.asarray(x).dtype == jnp.bool_:
        raise ValueError(f"{name} must hold numbers, not bool")
    x = as_float(x, name)
    if x.dtype not in (jnp.float32, jnp.float64):
        raise ValueError(f"{name} must be float32 or float64 (or integer), got {x.dtype}")
    return x


def _float_dtype(dtype):
    dtype = jnp.dtype(dtype or jnp.result_type(float))
    if not jnp.issubdtype(dtype, jnp.floating):
        raise ValueError(f"dtype must be a floating dtype (float32 or float64), got {dtype}")
    if dtype not in (jnp.float32, jnp.float64):
        raise ValueError(f"dtype must be float32 or float64, got {dtype}")
    return dtype


def _points(P, name: str) -> tuple[jax.Array, bool]:
    """``P`` as a float array ``(..., k + 1, d)``, and whether it came as one scalar curve ``(k + 1,)``."""
    P = _float(P, name)
    scalar = P.ndim == 1
    if scalar:
        P = P[:, None]
    if P.ndim < 2:
        raise ValueError(f"{name} must have shape (..., k + 1, d) or (k + 1,), got {tuple(P.shape)}")
    if P.shape[-2] < 2:
        raise ValueError(f"{name} must hold at least 2 points (degree >= 1) along axis -2, got shape {tuple(P.shape)}")
    return P, scalar


# --------------------------------------------------------------------------------------------
# The Bernstein basis and the matrix M
# --------------------------------------------------------------------------------------------


def bernstein_basis(k: int, t) -> jax.Array:
    """All ``k + 1`` Bernstein polynomials of degree ``k`` at ``t``: ``(...) -> (..., k + 1)``.

    Parameters
    ----------
    k : int
        The degree, ``k >= 1`` (a Python integer: it fixes the output shape).
    t : array_like, shape ``(...)``
        Parameters, usually in ``[0, 1]`` (any real ``t`` is accepted).

    Returns
    -------
    jax.Array, shape ``(..., k + 1)``
        ``B_i^k(t) = C(k, i) t^i (1 - t)^(k - i)`` for ``i = 0 … k``. For ``t`` in ``[0, 1]`` the
        values are non-negative and sum to 1 (partition of unity).

    Notes
    -----
    Computed by the triangular recurrence ``B_i^r = (1 - t) B_i^(r-1) + t B_(i-1)^(r-1)``, which uses
    only convex combinations on ``[0, 1]`` (no powers, no binomials, no cancellation) and is
    smooth in ``t`` everywhere, the end points included.
    """
    return _bernstein(_degree(k), _float(t, "t"))


@functools.partial(jax.jit, static_argnums=0)
def _bernstein(k: int, t: jax.Array) -> jax.Array:
    # Fixed-length recurrence: after r rounds entries i > r are still exactly 0, so one
    # (k+1)-vector and a rolled loop suffice (compile time independent of k).
    t = t[..., None]
    b0 = jnp.zeros(t.shape[:-1] + (k + 1,), t.dtype).at[..., 0].set(1)

    def round_(_, b):
        return (1 - t) * b + t * jnp.concatenate([jnp.zeros_like(b[..., :1]), b[..., :-1]], axis=-1)

    return jax.lax.fori_loop(0, k, round_, b0)


def bernstein_matrix(nodes) -> jax.Array:
    """The Bernstein–Vandermonde matrix ``M_ji = B_i^k(t_j)`` of GG III.7 Eq. (3): ``(..., k+1) -> (..., k+1, k+1)``.

    Row ``j`` holds the basis at node ``t_j``, so ``M @ P`` evaluates the curve with control points
    ``P`` at the nodes. The degree is ``k = nodes.shape[-1] - 1``.
    """
    nodes = _float(nodes, "nodes")
    if nodes.ndim < 1 or nodes.shape[-1] < 2:
        raise ValueError(f"nodes must have shape (..., k + 1) with k >= 1, got {tuple(nodes.shape)}")
    return bernstein_basis(nodes.shape[-1] - 1, nodes)


def equispaced_nodes(k: int, dtype=None) -> jax.Array:
    """The gem's nodes ``t_j = j / k``, ``j = 0 … k`` (GG III.7 Eq. (4)); shape ``(k + 1,)``.

    ``dtype`` is float32 or float64 (default: JAX's default float); anything else raises ``ValueError``.
    """
    k = _degree(k)
    return jnp.arange(k + 1, dtype=_float_dtype(dtype)) / k


def chebyshev_nodes(k: int, dtype=None) -> jax.Array:
    """Chebyshev–Lobatto nodes on ``[0, 1]``, ``t_j = (1 - cos(π j / k)) / 2``; shape ``(k + 1,)``.

    They include both end points (so ``P_0 = V_0`` and ``P_k = V_k`` still hold) and cluster towards
    them; polynomial interpolation at these nodes has a Lebesgue constant that grows like
    ``(2/π) log k`` instead of ``2^k / (e k log k)`` for equally spaced nodes, which removes the
    Runge oscillation and lowers the condition number of ``M``. Computed as ``sin²(π j / 2k)``, which
    is exact at both ends and symmetric.
    """
    k = _degree(k)
    dtype = _float_dtype(dtype)
    j = np.arange(k + 1)
    t = np.sin(np.pi * j / (2 * k)) ** 2
    t = 0.5 * (t + (1.0 - t[::-1]))  # exact mirror symmetry t_j + t_(k-j) = 1
    t[0], t[-1] = 0.0, 1.0
    return jnp.asarray(t, dtype=dtype)


# --------------------------------------------------------------------------------------------
# The exact inverse (rational arithmetic, not traced)
# --------------------------------------------------------------------------------------------


def _fraction_nodes(k: int, nodes) -> tuple[Fraction, ...]:
    if nodes is None:
        return tuple(Fraction(j, k) for j in range(k + 1))
    nodes = list(nodes)
    if any(isinstance(x, (bool, np.bool_, float, np.floating)) for x in nodes):
        # Fraction(0.1) is 3602879701896397/2**55, not 1/10: binary floats are refused, not silently expanded.
        raise ValueError(f"nodes must be exact rationals (int, Fraction, decimal string such as '0.1'), got {nodes!r}")
    try:
        fr = tuple(Fraction(x) for x in nodes)
    except (TypeError, ValueError, OverflowError) as err:
        raise ValueError(f"nodes must be finite exact rationals (int, Fraction, decimal string), got {nodes!r}") from err
    if len(fr) != k + 1:
        raise ValueError(f"degree {k} needs {k + 1} nodes, got {len(fr)}")
    if len(set(fr)) != len(fr):
        raise ValueError(f"nodes must be distinct (M is singular otherwise), got {[str(x) for x in fr]}")
    return fr


@functools.lru_cache(maxsize=64)
def _exact_inverse(nodes: tuple[Fraction, ...]) -> tuple[tuple[Fraction, ...], ...]:
    k = len(nodes) - 1
    n = k + 1
    # Augmented [M | I], Gauss–Jordan in exact rationals.
    rows = [
        [Fraction(math.comb(k, i)) * (1 - t) ** (k - i) * t**i for i in range(n)] + [Fraction(int(r == c)) for c in range(n)]
        for r, t in enumerate(nodes)
    ]
    for c in range(n):
        p = next(r for r in range(c, n) if rows[r][c] != 0)  # distinct nodes => M is nonsingular
        rows[c], rows[p] = rows[p], rows[c]
        piv = rows[c][c]
        rows[c] = [x / piv for x in rows[c]]
        for r in range(n):
            if r != c and rows[r][c] != 0:
                f = rows[r][c]
                rows[r] = [x - f * y for x, y in zip(rows[r], rows[c])]
    return tuple(tuple(row[n:]) for row in rows)


def exact_inverse(k: int, nodes: Sequence | None = None) -> tuple[tuple[Fraction, ...], ...]:
    """``M⁻¹`` in exact rational arithmetic, as a ``(k + 1) × (k + 1)`` tuple of ``fractions.Fraction``.

    Parameters
    ----------
    k : int
        Degree, ``k >= 1``.
    nodes : sequence of ``k + 1`` rationals, optional
        Distinct parameters ``t_j`` (ints, ``Fraction`` or strings such as ``"1/3"`` or ``"0.1"``); the
        default is the gem's ``j / k``. Binary floats are refused (``Fraction(0.1)`` is not ``1/10``).

    Returns
    -------
    tuple of tuples of Fraction
        ``inv[i][j]``: the weight of data point ``V_j`` in control point ``P_i``, so
        ``P_i = Σ_j inv[i][j] V_j``. Each row sums to 1.

    Notes
    -----
    Gauss–Jordan elimination on ``M_ji = C(k, i) (1 - t_j)^(k - i) t_j^i`` with ``Fraction``
    arithmetic: the result is exact, whatever the conditioning. Cost ``O(k³)`` big-rational
    operations (about a second at ``k = 35``, ten at ``k = 60``); results are cached. Raises ``ValueError`` for
    a degree that is not an integer ``>= 1``, for floats, infinities or non-numbers among the nodes, and for
    repeated nodes.
    """
    k = _degree(k)
    return _exact_inverse(_fraction_nodes(k, nodes))


def integer_table(k: int, nodes: Sequence | None = None) -> tuple[tuple[int, ...], ...]:
    """``M⁻¹`` in the layout of the gem's C tables: each row is ``(denominator, numerator_0, …, numerator_k)``.

    The denominator is the least common denominator of the row, so the numerators have no common
    factor with it; ``P_i = Σ_j row[1 + j] V_j / row[0]``. For ``k = 1 … 8`` and the default nodes
    this is the table ``IB{k+1}`` of ``bzrinter.c`` (GG III.7, p. 136), which stores the numbers as
    32-bit ``long``; see :func:`exact_inverse` for the arguments.
    """
    table = []
    for row in exact_inverse(k, nodes):
        den = math.lcm(*(x.denominator for x in row))
        table.append((den, *(int(x * den) for x in row)))
    return tuple(table)


#: The largest degree of the table path (:func:`inverse_matrix`, :func:`interpolating_control_points` without
#: nodes). From degree 39 on ``eps64 ||M⁻¹||_∞ > 1``: even a float64 table keeps no correct digit of ``P``.
MAX_TABLE_DEGREE = 38


def _table_degree(k) -> int:
    k = _degree(k)
    if k > MAX_TABLE_DEGREE:
        raise ValueError(
            f"degree {k} is above MAX_TABLE_DEGREE = {MAX_TABLE_DEGREE}: there eps64 * ||M^-1||_inf > 1, so even "
            "float64 control points from the table have no correct digit. Use fewer points per curve (a piecewise "
            "curve), or explicit nodes such as chebyshev_nodes(k) (a solve, checked by condition_number)."
        )
    return k


def inverse_matrix(k: int, dtype=None) -> jax.Array:
    """``M⁻¹`` for the gem's nodes ``j / k`` as a float array ``(k + 1, k + 1)``, each entry correctly rounded.

    Converted from :func:`exact_inverse` (``float(Fraction)`` rounds correctly to float64, then
    to ``dtype``), so the table itself has only its representation error; see
    :func:`interpolating_control_points` for what the product ``M⁻¹ V`` then loses. Degrees above
    :data:`MAX_TABLE_DEGREE` raise ``ValueError``.
    """
    return jnp.asarray(_inverse_float64(_table_degree(k)), dtype=_float_dtype(dtype))


@functools.lru_cache(maxsize=64)
def _inverse_float64(k: int) -> np.ndarray:
    table = np.array([[float(x) for x in row] for row in exact_inverse(k)])
    table.flags.writeable = False
    return table


def table_error_bound(k: int, dtype=None) -> float:
    """``eps · ||M⁻¹||_∞`` for the gem's nodes ``j / k``: the relative accuracy of the table path.

    ``|P_computed - P| ≲ eps ||M⁻¹||_∞ ||V||_∞`` (each control point is a dot product of a row of ``M⁻¹``
    with the data, whose terms cancel), and the curve evaluated back at the nodes misses the data by about
    as much. The bound grows like ``2.7^k``: in float32 it passes ``1e-3`` at degree 11, the warning level
    ``1e-2`` at degree 14 and 1 at degree 19; in float64 ``1e-2`` at degree 34 and 1 at degree 39.
    """
    eps = float(jnp.finfo(_float_dtype(dtype)).eps)
    return eps * float(np.abs(_inverse_float64(_table_degree(k))).sum(axis=1).max())


# --------------------------------------------------------------------------------------------
# Interpolation and evaluation
# --------------------------------------------------------------------------------------------


def interpolating_control_points(V, nodes=None) -> jax.Array:
    """Control points ``P`` of the degree-``k`` Bézier curve through ``k + 1`` points ``V``.

    Parameters
    ----------
    V : array_like, shape ``(..., k + 1, d)`` or ``(k + 1,)``
        The points to interpolate, ``k >= 1``; batch dimensions lead. A 1-D array is one scalar
        curve (the same as ``V[:, None]``, with the coordinate axis dropped from the result).
    nodes : array_like, shape ``(..., k + 1)``, optional
        Distinct, finite parameters ``t_j`` at which the curve must pass through ``V_j`` (broadcast
        against the batch of ``V``). The default is the gem's ``j / k``.

    Returns
    -------
    jax.Array, shape ``(..., k + 1, d)`` (``(..., k + 1)`` for 1-D ``V``)
        ``P`` with ``de_casteljau(P, t_j) = V_j`` for every ``j``.

    Warns
    -----
    IllConditionedWarning
        Without ``nodes``: when ``table_error_bound(k, dtype) = eps ||M⁻¹||_∞`` exceeds
        ``WARN_RELATIVE_ERROR`` (1e-2), i.e. from degree 14 in float32 and from degree 34 in float64 (the
        degree and dtype are static, so this warning is given under ``jit`` too, when tracing).
        Called eagerly with explicit ``nodes`` whose matrix has ``condition_number(nodes) * eps``
        above ``WARN_RELATIVE_ERROR``, ``eps`` the machine epsilon of the result: the control
        points may have lost all their accuracy. Near-repeated nodes do this: with nodes
        ``[0, 0.5, 0.5 + 1e-15, 1]`` in float64, ``cond_2(M) ≈ 1.4e15`` and ``P`` reaches ``6.7e14`` for
        data of size 3. Under ``jit`` nothing is checked; call :func:`condition_number` to check.

    Raises
    ------
    ValueError
        Shapes that do not match; bool, float16 or bfloat16 data; without ``nodes``, a degree above
        :data:`MAX_TABLE_DEGREE` (38); called eagerly, nodes that repeat (``M`` is singular) or are not
        finite. Under ``jit`` repeated nodes give non-finite output (inf or NaN) and NaN nodes NaN.

    Notes
    -----
    With the default nodes this is GG III.7 Eq. (5), ``P = M⁻¹ V``, with the exact inverse of
    :func:`inverse_matrix` rounded once to the working precision: a fixed ``O(k²)`` product per
    coordinate instead of the ``O(k³)`` solve of Eq. (3). Each control point is a single dot
    product with correctly rounded weights, but its terms cancel: the error is bounded by about
    ``eps ||M⁻¹||_∞ ||V||_∞`` (:func:`table_error_bound` times ``max |V|``), not by a few ulps of
    ``max |P|``. For rough data ``max |P|`` is itself near ``||M⁻¹||_∞ ||V||_∞`` and the two agree; for
    smooth data ``P`` is small and the error is not: for ``V = 1`` (exact ``P = 1``) float32 is off by
    about ``5e-4`` at degree 12 and by more than 1 at degree 20. Hence the warning above.

    With other nodes the system ``M(nodes) P = V`` is solved by LU with partial pivoting
    (``jnp.linalg.solve``), which is differentiable in both ``V`` and the nodes; its relative error
    is bounded by about ``cond_2(M) · eps``, hence the warning. ``P`` is linear in ``V``:
    ``∂P/∂V = M⁻¹``.

    Examples
    --------
    >>> V = jnp.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 0.0]])
    >>> P = interpolating_control_points(V)
    >>> bool(jnp.allclose(de_casteljau(P, 1 / 3), V[1], atol=1e-5))
    True
    """
    V, scalar = _points(V, "V")
    n = V.shape[-2]
    if nodes is None:
        bound = table_error_bound(n - 1, V.dtype)
        if bound > WARN_RELATIVE_ERROR:
            warnings.warn(
                f"degree {n - 1} in {V.dtype}: the table path is accurate only to about eps * ||M^-1||_inf * max|V| "
                f"= {bound:.1e} * max|V|, so the control points may have no correct digit. Use float64, fewer "
                "points per curve (a piecewise curve), or explicit nodes such as chebyshev_nodes(k).",
                IllConditionedWarning,
                stacklevel=2,
            )
        P = _apply_inverse(inverse_matrix(n - 1, V.dtype), V)
    else:
        nodes = _float(nodes, "nodes")
        check_trailing_shape(nodes, (n,), "nodes")
        if is_concrete(nodes):
            _check_nodes(np.asarray(nodes), jnp.result_type(V.dtype, nodes.dtype))
        P = _solve(nodes, V)
    return P[..., 0] if scalar else P


def _check_nodes(nodes: np.ndarray, dtype) -> None:
    """Eager checks of explicit nodes: finite, distinct, and a matrix that the working precision can solve."""
    if not np.all(np.isfinite(nodes)):
        raise ValueError(f"nodes must be finite, got {nodes.tolist()}")
    gaps = np.diff(np.sort(nodes, axis=-1), axis=-1)
    if np.any(gaps == 0):
        raise ValueError(f"nodes must be distinct along the last axis (M is singular otherwise), got {nodes.tolist()}")
    cond = float(np.max(_cond_float64(nodes)))
    eps = float(jnp.finfo(dtype).eps)
    if not cond * eps <= WARN_RELATIVE_ERROR:
        warnings.warn(
            f"ill-conditioned nodes: cond_2(M) = {cond:.1e}, so the control points may be wrong by up to "
            f"cond * eps = {cond * eps:.1e} relative to their size (closest nodes {float(gaps.min()):.1e} apart). "
            "Spread the nodes, or lower the degree.",
            IllConditionedWarning,
            stacklevel=3,
        )


def _cond_float64(nodes: np.ndarray) -> np.ndarray:
    """``cond_2`` of the Bernstein–Vandermonde matrix of each set of nodes, in float64 NumPy (eager checks)."""
    t = np.asarray(nodes, np.float64)[..., :, None]
    k = t.shape[-2] - 1
    i = np.arange(k + 1)
    binom = np.array([math.comb(k, int(j)) for j in i], np.float64)
    M = binom * t**i * (1 - t) ** (k - i)
    with np.errstate(all="ignore"):
        return np.linalg.cond(M)


def condition_number(nodes) -> jax.Array:
    """The 2-norm condition number ``cond_2(M)`` of the interpolation matrix ``M_ji = B_i^k(t_j)``.

    Parameters
    ----------
    nodes : array_like, shape ``(..., k + 1)``
        The parameters ``t_j`` (``k >= 1``).

    Returns
    -------
    jax.Array, shape ``(...)``
        ``σ_max(M) / σ_min(M)``; exactly ``inf`` when two nodes coincide (``M`` is singular; the singular
        values alone would give about ``1 / eps``). ``cond_2(M) · eps`` bounds the relative
        error of the control points that :func:`interpolating_control_points` computes by a solve,
        and ``cond_2(M)`` is how much the curve can amplify a relative change in the data at the
        nodes. It grows like ``2.6^k`` for the gem's nodes ``j / k`` (``cond_2 ≈ 458`` at ``k = 8``),
        like ``2^k`` for :func:`chebyshev_nodes`, and like ``1 / gap`` when two nodes are ``gap``
        apart. Computed from the singular values (``jnp.linalg.cond``), so jit-able; it is accurate
        to about ``cond_2 · eps`` relative.
    """
    M = bernstein_matrix(nodes)
    return _cond(M, jnp.asarray(nodes, M.dtype))


@jax.jit
def _cond(M: jax.Array, nodes: jax.Array) -> jax.Array:
    repeated = jnp.any(jnp.diff(jnp.sort(nodes, axis=-1), axis=-1) == 0, axis=-1)
    return jnp.where(repeated, jnp.inf, jnp.linalg.cond(M))


@jax.jit
def _apply_inverse(Minv: jax.Array, V: jax.Array) -> jax.Array:
    return jnp.einsum("ij,...jd->...id", Minv, V)


@jax.jit
def _solve(nodes: jax.Array, V: jax.Array) -> jax.Array:
    dtype = jnp.result_type(V.dtype, nodes.dtype)
    M = _bernstein(nodes.shape[-1] - 1, nodes.astype(dtype))
    batch = jnp.broadcast_shapes(M.shape[:-2], V.shape[:-2])
    M = jnp.broadcast_to(M, batch + M.shape[-2:])
    V = jnp.broadcast_to(V.astype(dtype), batch + V.shape[-2:])
    return jnp.linalg.solve(M, V)


def de_casteljau(P, t) -> jax.Array:
    """Evaluate the Bézier curve with control points ``P`` at ``t`` by de Casteljau's algorithm.

    Parameters
    ----------
    P : array_like, shape ``(..., k + 1, d)`` or ``(k + 1,)``
        Control points, ``k >= 1``; a 1-D array is one scalar curve.
    t : array_like, shape ``(...)``
        Parameters; broadcast against the batch shape ``P.shape[:-2]``. To evaluate each of ``n``
        curves at the same ``m`` parameters pass ``P[:, None]`` (``(n, 1, k+1, d)``) and ``t``
        (``(m,)``) to get ``(n, m, d)``.

    Returns
    -------
    jax.Array, shape ``broadcast(P.shape[:-2], t.shape) + (d,)``
        The curve points ``B(t)`` (shape ``t.shape`` for a scalar curve).

    Notes
    -----
    ``k`` rounds of repeated linear interpolation ``P_i ← (1 - t) P_i + t P_(i+1)``: ``k(k+1)/2``
    convex combinations per coordinate. For ``t`` in ``[0, 1]`` it is backward stable, which the
    evaluation of the power form is not. Outside ``[0, 1]`` it extrapolates (correctly, but the
    combinations are no longer convex).
    """
    P, scalar = _points(P, "P")
    B = _de_casteljau(P, _float(t, "t"))
    return B[..., 0] if scalar else B


@jax.jit
def _de_casteljau(P: jax.Array, t: jax.Array) -> jax.Array:
    dtype = jnp.result_type(P.dtype, t.dtype)
    P, t = P.astype(dtype), t.astype(dtype)[..., None, None]
    b = P
    # Unrolled (k is static): XLA fuses the whole triangle into one elementwise kernel, which is
    # several times faster than a rolled loop that materialises every level.
    for _ in range(P.shape[-2] - 1):
        b = (1 - t) * b[..., :-1, :] + t * b[..., 1:, :]
    batch = jnp.broadcast_shapes(P.shape[:-2], t.shape[:-2])
    return jnp.broadcast_to(b[..., 0, :], batch + P.shape[-1:])


def hodograph(P) -> jax.Array:
    """Control points of the derivative curve, ``k (P_(i+1) - P_i)``: ``(..., k + 1, d) -> (..., k, d)``.

    A 1-D ``P`` (a scalar curve, ``(k + 1,)``) gives ``(k,)``.

    ``de_casteljau(hodograph(P), t)`` is ``dB/dt``. For ``k = 1`` the result is a single point, the
    constant velocity of the segment (a degree-0 "curve", which :func:`de_casteljau` does not take).
    """
    P, scalar = _points(P, "P")
    k = P.shape[-2] - 1
    H = k * (P[..., 1:, :] - P[..., :-1, :])
    return H[..., 0] if scalar else H


def interpolate(V, t, nodes=None) -> jax.Array:
    """The interpolating Bézier curve through ``V`` (at ``nodes``, default ``j / k``) evaluated at ``t``.

    ``de_casteljau(interpolating_control_points(V, nodes), t)``; shapes as there (a 1-D ``V`` is one
    scalar curve and gives shape ``t.shape``).
    """
    return de_casteljau(interpolating_control_points(V, nodes), t)
