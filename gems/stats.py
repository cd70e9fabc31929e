"""Goodness-of-fit tests for uniformity on SO(3): a battery for Haar-distributed rotations.

A sampler of "uniform random rotations" is easy to get subtly wrong (GG III.6 exists because one
published method was), and no single statistic sees every mistake. Each test below has a stated
null hypothesis (the sample is i.i.d. from Haar measure on SO(3), the rotation group's unique
bi-invariant probability), a statistic with a known null distribution, and a documented *blind
spot*: a kind of non-uniformity it cannot detect. :func:`haar_battery` runs them together; the
union of their views is what makes a pass meaningful.

Every test accepts rotations as unit quaternions ``(..., 4)`` (scalar-first ``(w, x, y, z)``; the
sign of ``q`` is irrelevant) or rotation matrices ``(..., 3, 3)``; batch axes are flattened into
one sample of size ``N``. Statistics are computed in float64 with NumPy; p-values come from
:mod:`scipy.stats` (Kolmogorov–Smirnov and χ² distributions). Tests that combine ``k`` KS tests
report the largest distance and the Bonferroni p-value ``min(1, k · min pᵢ)``, which is
conservative. A test *passes* when its p-value is at least ``alpha`` (default ``1e-3``).

Facts about Haar measure used here (GG III.6, pp. 127–132, and Mardia & Jupp 2000):

* the rotation angle θ ∈ [0, π] has density ``(1 − cos θ)/π`` and CDF ``(θ − sin θ)/π``;
* the rotation axis is uniform on S², independent of the angle;
* each component ``|q_i|`` of the unit quaternion has density ``(4/π)√(1 − x²)`` on [0, 1], CDF
  ``(2/π)(x√(1 − x²) + arcsin x)`` and mean ``4/(3π)``;
* each matrix entry ``M_ij = e_iᵀ M e_j`` is uniform on [−1, 1] (Archimedes: ``M e_j`` is a
  uniform point of the sphere);
* ``E[qqᵀ] = I/4``, equivalently ``E[M] = 0``;
* the matrix coefficients of the irreducible representations ``D^l`` (``l ≥ 1``) have mean 0 and
  are orthogonal with ``E[D^l_ab D^l_cd] = δ_ac δ_bd /(2l + 1)`` (Peter–Weyl/Schur); in
  particular the characters ``χ_l(θ) = 1 + 2 Σ_{m ≤ l} cos mθ`` are orthonormal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import jax
import jax.numpy as jnp
import numpy as np
from scipy import stats as _st

from gems.transform import quaternion as quat

__all__ = [
    "haar_angle_pdf",
    "haar_angle_cdf",
    "abs_component_pdf",
    "abs_component_cdf",
    "as_quaternions",
    "as_matrices",
    "StatResult",
    "BatteryResult",
    "angle_test",
    "weyl_test",
    "component_test",
    "axis_test",
    "entry_test",
    "bingham_test",
    "moment_test",
    "invariance_test",
    "two_sample_test",
    "haar_battery",
    "DEFAULT_R0",
    "ALPHA",
]

ALPHA = 1e-3
"""The project's default significance level per test."""

DEFAULT_R0 = np.array(
    [math.cos(1.0), *(math.sin(1.0) * np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0))]
)
"""The fixed rotation of :func:`invariance_test`: 2 rad about ``(1, 2, 3)/√14``, as a quaternion.

A generic rotation, chosen so that it is not a symmetry of the usual mistakes (turns about a
coordinate axis are symmetries of naive Euler angles)."""


# --------------------------------------------------------------------------------------------
# Haar densities


def haar_angle_pdf(theta):
    """Density of the rotation angle of a Haar rotation, ``(1 − cos θ)/π`` on ``[0, π]`` (0 outside)."""
    t = np.asarray(theta, dtype=float)
    return np.where((t >= 0) & (t <= np.pi), (1.0 - np.cos(t)) / np.pi, 0.0)


def haar_angle_cdf(theta):
    """CDF of the Haar rotation angle, ``(θ − sin θ)/π`` on ``[0, π]`` (clipped to [0, 1] outside)."""
    t = np.clip(np.asarray(theta, dtype=float), 0.0, np.pi)
    return (t - np.sin(t)) / np.pi


def abs_component_pdf(x):
    """Density of ``|q_i|`` for a uniform unit quaternion, ``(4/π)√(1 − x²)`` on ``[0, 1]``."""
    x = np.asarray(x, dtype=float)
    inside = (x >= 0) & (x <= 1)
    return np.where(inside, 4.0 / np.pi * np.sqrt(np.clip(1.0 - x * x, 0.0, None)), 0.0)


def abs_component_cdf(x):
    """CDF of ``|q_i|``, ``(2/π)(x√(1 − x²) + arcsin x)`` on ``[0, 1]`` (GG III.6, p. 131)."""
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return 2.0 / np.pi * (x * np.sqrt(1.0 - x * x) + np.arcsin(x))


def _uniform_pm1_cdf(x):
    return np.clip((np.asarray(x) + 1.0) / 2.0, 0.0, 1.0)


# --------------------------------------------------------------------------------------------
# the sample


_from_matrix = jax.jit(quat.from_matrix)


def _kind(shape) -> str:
    if len(shape) >= 2 and tuple(shape[-2:]) == (3, 3):
        return "matrix"
    if len(shape) >= 1 and shape[-1] == 4:
        return "quaternion"
    raise ValueError(f"rotations must have shape (..., 4) (quaternions) or (..., 3, 3) (matrices), got {tuple(shape)}")


class _Sample:
    """A flattened sample of rotations with its derived quantities computed once, lazily."""

    def __init__(self, rotations, min_n: int = 2):
        arr = np.asarray(rotations)  # kept in its own precision (float32 samples stay float32)
        if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
            raise ValueError(f"rotations must be an array of real numbers, got dtype {arr.dtype}")
        kind = _kind(arr.shape)
        arr = arr.reshape((-1, 3, 3) if kind == "matrix" else (-1, 4))
        if arr.shape[0] < min_n:
            raise ValueError(f"a statistical test needs at least {min_n} rotations, got {arr.shape[0]}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("rotations contain NaN or infinite values")
        self.kind, self._arr, self.n = kind, arr, int(arr.shape[0])

    @cached_property
    def q(self) -> np.ndarray:
        """Unit quaternions ``(N, 4)`` with ``w >= 0``, float64."""
        q = _from_matrix(jnp.asarray(self._arr, jnp.result_type(float))) if self.kind == "matrix" else self._arr
        q = np.asarray(q, dtype=np.float64)
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        return np.where(q[:, :1] < 0, -q, q)

    @cached_property
    def m(self) -> np.ndarray:
        """Rotation matrices ``(N, 3, 3)``, float64."""
        if self.kind == "matrix":
            return np.asarray(self._arr, dtype=np.float64)
        # GG III.6's matrix (p. 128) of the normalised float64 quaternion, in NumPy: exact to float64
        # rounding whatever the input precision, and no XLA compilation for each new sample size
        w, x, y, z = self.q.T
        rows = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
        return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)

    @cached_property
    def angle(self) -> np.ndarray:
        """Rotation angles in ``[0, π]``."""
        q = self.q
        return 2.0 * np.arctan2(np.linalg.norm(q[:, 1:], axis=-1), np.abs(q[:, 0]))

    @cached_property
    def axis(self) -> np.ndarray:
        v = self.q[:, 1:]
        s = np.linalg.norm(v, axis=-1, keepdims=True)
        return np.where(s > 0, v / np.where(s > 0, s, 1.0), np.array([0.0, 0.0, 1.0]))


def _sample(rotations) -> _Sample:
    return rotations if isinstance(rotations, _Sample) else _Sample(rotations)


def as_quaternions(rotations) -> np.ndarray:
    """Rotations (quaternions or matrices) as float64 unit quaternions ``(N, 4)`` with ``w >= 0``."""
    return _sample(rotations).q


def as_matrices(rotations) -> np.ndarray:
    """Rotations (quaternions or matrices) as float64 rotation matrices ``(N, 3, 3)``."""
    return _sample(rotations).m


# --------------------------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class StatResult:
    """The outcome of one test: ``passed`` means *not rejected* at level ``alpha``."""

    name: str
    statistic: float
    pvalue: float
    alpha: float
    n: int
    null: str

    @property
    def passed(self) -> bool:
        return bool(self.pvalue >= self.alpha)

    def __str__(self) -> str:
        verdict = "pass" if self.passed else "REJECT"
        return f"{self.name}: statistic {self.statistic:.4g}, p = {_fmt_p(self.pvalue)} ({verdict} at α = {self.alpha:g}; null: {self.null})"


def _fmt_p(p: float) -> str:
    if not np.isfinite(p):
        return "nan"
    if p < 1e-300:
        return "<1e-300"
    return f"{p:.2g}" if p >= 0.01 else f"{p:.1e}"


@dataclass(frozen=True)
class BatteryResult:
    """All the tests of :func:`haar_battery`; ``passed`` is true when none rejects."""

    results: tuple[StatResult, ...]
    alpha: float
    n: int

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def pvalues(self) -> dict[str, float]:
        return {r.name: r.pvalue for r in self.results}

    @property
    def rejected(self) -> list[str]:
        return [r.name for r in self.results if not r.passed]

    def __getitem__(self, name: str) -> StatResult:
        for r in self.results:
            if r.name == name:
                return r
        raise KeyError(name)

    def table(self) -> str:
        """A fixed-width text table: test, statistic, p-value, verdict."""
        lines = [f"{'test':<12} {'statistic':>11} {'p-value':>9}  verdict (α = {self.alpha:g}, N = {self.n})"]
        for r in self.results:
            lines.append(f"{r.name:<12} {r.statistic:>11.4g} {_fmt_p(r.pvalue):>9}  {'pass' if r.passed else 'REJECT'}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def _ks_columns(data, cdf) -> list[tuple[float, float]]:
    """One-sample two-sided KS tests of each column of ``data`` (N, k) against ``cdf``: [(D, p), …].

    The same statistic and p-value as ``scipy.stats.kstest`` (which always uses the exact law of
    ``D``, ``kstwo``), computed for all columns at once: ``kstest``'s per-call overhead dominated
    the battery at small ``N``, where the second-level calibration test runs it hundreds of times.
    """
    x = np.sort(np.asarray(data, dtype=np.float64).reshape(len(data), -1), axis=0)
    n = x.shape[0]
    f = cdf(x)
    i = np.arange(1, n + 1, dtype=np.float64)[:, None]
    d = np.maximum((i / n - f).max(axis=0), (f - (i - 1) / n).max(axis=0))
    p = np.clip(_st.kstwo.sf(d, n), 0.0, 1.0)
    return [(float(a), float(b)) for a, b in zip(d, p)]


def _ks(data, cdf) -> tuple[float, float]:
    return _ks_columns(np.asarray(data)[:, None], cdf)[0]


def _prob_outside_square(n: int, h: int) -> float:
    """P(D_{n,n} ≥ h/n) for two samples of size n: the exact law scipy's ``ks_2samp`` uses (Hodges 1957)."""
    p = 0.0
    k = n // h
    while k >= 0:
        p1 = 1.0
        for j in range(h):
            p1 = (n - k * h - j) * p1 / (n + k * h + j + 1)
        p = p1 * (1.0 - p)
        k -= 1
    return 2.0 * p


def _ks2_columns(a, b) -> list[tuple[float, float]]:
    """Two-sample two-sided KS tests of the columns of ``a`` (n1, k) against those of ``b`` (n2, k).

    The statistic and p-value of ``scipy.stats.ks_2samp`` (method ``"auto"``): the exact law for
    equal sizes up to 10 000, Smirnov's asymptotic law above; unequal small sizes go to scipy.
    """
    a = np.sort(np.asarray(a, dtype=np.float64).reshape(len(a), -1), axis=0)
    b = np.sort(np.asarray(b, dtype=np.float64).reshape(len(b), -1), axis=0)
    n1, n2 = a.shape[0], b.shape[0]
    out = []
    for j in range(a.shape[1]):
        if n1 != n2 and max(n1, n2) <= 10000:
            r = _st.ks_2samp(a[:, j], b[:, j])
            out.append((float(r.statistic), float(r.pvalue)))
            continue
        both = np.concatenate([a[:, j], b[:, j]])
        diff = np.searchsorted(a[:, j], both, side="right") / n1 - np.searchsorted(b[:, j], both, side="right") / n2
        d = float(max(diff.max(), np.clip(-diff.min(), 0.0, 1.0)))
        if max(n1, n2) <= 10000:  # equal sizes: exact
            h = int(np.round(d * n1))
            d = h / n1
            p = 1.0 if h == 0 else _prob_outside_square(n1, h)
        else:
            m, n = sorted([float(n1), float(n2)], reverse=True)
            p = float(_st.kstwo.sf(d, np.round(m * n / (m + n))))
        out.append((d, float(np.clip(p, 0.0, 1.0))))
    return out


def _bonferroni(pairs) -> tuple[float, float]:
    ds, ps = zip(*pairs)
    return float(max(ds)), float(min(1.0, len(ps) * min(ps)))


# --------------------------------------------------------------------------------------------
# the tests


def angle_test(rotations, alpha: float = ALPHA) -> StatResult:
    """Kolmogorov–Smirnov test of the rotation angle against ``F(θ) = (θ − sin θ)/π``.

    Null: the angles are i.i.d. with the Haar density ``(1 − cos θ)/π`` on ``[0, π]``. Statistic:
    the KS distance ``D = sup |F_N − F|``, p-value from its exact/asymptotic law. It catches the
    classic mistake of a uniform angle (GG III.6, p. 128; ``D = 1/π`` in the limit). Blind to
    everything that does not change the angle's distribution: a biased or angle-dependent axis
    passes. (The KS test of ``|w| = cos(θ/2)`` is the same test.)
    """
    s = _sample(rotations)
    d, p = _ks(s.angle, haar_angle_cdf)
    return StatResult("angle", d, p, alpha, s.n, "KS vs (θ − sin θ)/π")


def weyl_test(rotations, degree: int = 8, alpha: float = ALPHA) -> StatResult:
    """Character (Weyl) test: the sample means of ``χ_1 … χ_L`` of the rotation angle should vanish.

    The irreducible characters of SO(3), ``χ_l(θ) = 1 + 2 Σ_{m=1}^{l} cos mθ = sin((l + ½)θ)/sin(θ/2)``,
    are orthonormal functions of the angle under Haar measure (Weyl's integration formula) and
    ``χ_0 = 1``. Null: i.i.d. Haar, so ``N Σ_{l=1}^{L} χ̄_l² → χ²_L``. More powerful than the KS
    angle test against smooth deviations of the angle density; like it, blind to the axis, and
    also to deviations orthogonal to the first ``L`` characters.
    """
    if not isinstance(degree, (int, np.integer)) or degree < 1:
        raise ValueError(f"degree must be a positive integer, got {degree!r}")
    s = _sample(rotations)
    t = s.angle
    m = np.arange(1, degree + 1)
    chi = 1.0 + 2.0 * np.cumsum(np.cos(np.outer(t, m)), axis=1)  # (N, L): χ_1 … χ_L
    stat = float(s.n * np.sum(np.mean(chi, axis=0) ** 2))
    return StatResult("weyl", stat, float(_st.chi2.sf(stat, degree)), alpha, s.n, f"χ²({degree})")


def component_test(rotations, alpha: float = ALPHA) -> StatResult:
    """KS tests of ``|w|, |x|, |y|, |z|`` against ``(2/π)(x√(1 − x²) + arcsin x)``, Bonferroni-combined.

    Null: each magnitude of a component of the unit quaternion has the density ``(4/π)√(1 − x²)``
    (GG III.6, pp. 130–131). Statistic: the largest of the four KS distances; p-value ``min(1,
    4 min pᵢ)``. ``|w|`` repeats the angle test; ``|x|, |y|, |z|`` see the axis too, but only
    through marginals in one fixed frame: dependence between the components, or a bias that
    leaves all four marginals intact, is invisible.
    """
    s = _sample(rotations)
    d, p = _bonferroni(_ks_columns(np.abs(s.q), abs_component_cdf))
    return StatResult("components", d, p, alpha, s.n, "4 KS vs (2/π)(x√(1−x²) + arcsin x), Bonferroni")


def axis_test(rotations, alpha: float = ALPHA) -> StatResult:
    """KS tests of the three components of the rotation axis against ``U(−1, 1)``, Bonferroni-combined.

    Null: the axis (of the representative with angle in ``[0, π]``) is uniform on S², so by
    Archimedes each coordinate is uniform on ``[−1, 1]``. Statistic: the largest of three KS
    distances. Catches axes that favour a direction or a plane. Blind to the angle distribution
    (a uniform axis with a wrong angle law, as in Arvo 1991, passes), to dependence between axis
    and angle, and to axis biases that keep the three marginals.
    """
    s = _sample(rotations)
    d, p = _bonferroni(_ks_columns(s.axis, _uniform_pm1_cdf))
    return StatResult("axis", d, p, alpha, s.n, "3 KS vs U(−1, 1), Bonferroni")


def entry_test(rotations, alpha: float = ALPHA) -> StatResult:
    """Archimedes test: KS of each of the nine matrix entries ``M_ij`` against ``U(−1, 1)``, Bonferroni-combined.

    Null: ``M e_j`` is uniform on the sphere for every column ``j``, so ``M_ij = e_iᵀ M e_j`` is
    uniform on ``[−1, 1]`` (GG III.4: the pole's image has a uniform z coordinate). Statistic: the
    largest of nine KS distances. It sees where the coordinate axes go, the thing a renderer sees.
    Blind to the joint distribution of the entries (only marginals in one frame are tested).
    """
    s = _sample(rotations)
    m = s.m.reshape(s.n, 9)
    d, p = _bonferroni(_ks_columns(m, _uniform_pm1_cdf))
    return StatResult("entries", d, p, alpha, s.n, "9 KS vs U(−1, 1), Bonferroni")


def bingham_test(rotations, alpha: float = ALPHA) -> StatResult:
    """Bingham's test of the second moments of the quaternion: ``12 N (tr T̄² − ¼) → χ²₉``.

    ``T̄ = (1/N) Σ qqᵀ`` is the scatter matrix of the antipodally symmetric sample; under the null
    (uniform on S³, i.e. Haar) ``E[T̄] = I/4`` and Bingham's statistic ``p(p + 2)/2 · N (tr T̄² − 1/p)``
    with ``p = 4`` is asymptotically χ² with ``(p − 1)(p + 2)/2 = 9`` degrees of freedom (Mardia &
    Jupp 2000, §10.7). It is the same statistic as ``3 N ‖M̄‖²_F``, the test of ``E[M] = 0``
    (:func:`moment_test` with ``degree=1``). Blind to every distribution whose second moments are
    uniform: the normalised cube, naive Euler angles and the subgroup map without its square
    roots all have ``E[qqᵀ] = I/4`` exactly.
    """
    s = _sample(rotations)
    t = s.q.T @ s.q / s.n
    stat = float(12.0 * s.n * (np.sum(t * t) - 0.25))
    return StatResult("bingham", stat, float(_st.chi2.sf(stat, 9)), alpha, s.n, "χ²(9)")


def _sym_traceless_basis() -> np.ndarray:
    e = np.eye(3)
    b = [
        (np.outer(e[0], e[1]) + np.outer(e[1], e[0])) / math.sqrt(2),
        (np.outer(e[0], e[2]) + np.outer(e[2], e[0])) / math.sqrt(2),
        (np.outer(e[1], e[2]) + np.outer(e[2], e[1])) / math.sqrt(2),
        (np.outer(e[0], e[0]) - np.outer(e[1], e[1])) / math.sqrt(2),
        (np.outer(e[0], e[0]) + np.outer(e[1], e[1]) - 2 * np.outer(e[2], e[2])) / math.sqrt(6),
    ]
    return np.stack(b)


_S2 = _sym_traceless_basis()


def moment_test(rotations, degree: int = 2, alpha: float = ALPHA) -> StatResult:
    """Peter–Weyl moment test: the representation matrices ``D^1 … D^L`` should average to zero.

    ``D^1(M) = M`` (3 × 3) and ``D^2(M)``, the 5 × 5 matrix of ``S ↦ M S Mᵀ`` on the orthonormal
    basis of symmetric traceless matrices, are irreducible orthogonal representations of SO(3). By
    Schur orthogonality their entries are uncorrelated under Haar measure with variance
    ``1/(2l + 1)`` and mean 0, so ``N Σ_l (2l + 1) ‖D̄^l‖²_F → χ²`` with ``Σ_l (2l + 1)²`` degrees of
    freedom (9 for ``degree=1``, 34 for ``degree=2``). In quaternions, degree ``l`` is the
    harmonic polynomials of degree ``2l`` on S³: ``degree=1`` is exactly Bingham's test
    (:func:`bingham_test`), ``degree=2`` adds the fourth moments of ``q``, which is what the
    normalised cube, naive Euler angles and the square-root-free subgroup map get wrong. Blind to
    deviations that only appear in harmonics of degree ``≥ 2·degree + 2`` in ``q``.
    """
    if degree not in (1, 2):
        raise ValueError(f"degree must be 1 or 2, got {degree!r}")
    s = _sample(rotations)
    m = s.m
    stat = 3.0 * s.n * float(np.sum(np.mean(m, axis=0) ** 2))
    df = 9
    if degree == 2:
        # D²_ab = tr(S_a M S_b Mᵀ) = Σ S_a[i,l] S_b[j,k] M_ij M_lk is linear in M ⊗ M, so its mean
        # needs only the 9 × 9 second-moment matrix of the entries.
        v = m.reshape(s.n, 9)
        c = (v.T @ v / s.n).reshape(3, 3, 3, 3)  # c[i, j, l, k] = mean of M_ij M_lk
        d2 = np.einsum("ail,bjk,ijlk->ab", _S2, _S2, c)
        stat += 5.0 * s.n * float(np.sum(d2**2))
        df += 25
    return StatResult("moments", stat, float(_st.chi2.sf(stat, df)), alpha, s.n, f"χ²({df})")


def invariance_test(rotations, r0=None, alpha: float = ALPHA) -> StatResult:
    """The Haar criterion itself: ``R₀X`` and ``XR₀`` must be distributed like ``X`` (GG III.6, p. 124).

    The sample is split into halves ``X_a``, ``X_b`` (independent under the null). Three two-sample
    KS tests compare ``angle(X_a)`` with ``angle(R₀X_b)``, ``(X_a)₃₃`` with ``(R₀X_b)₃₃`` and
    ``(X_a)₃₃`` with ``(X_bR₀)₃₃`` (the angle is conjugation invariant, so left and right agree on
    it); p-value by Bonferroni. It needs no formula for the Haar distribution, only the group
    action. Blind to every distribution invariant under ``R₀`` (so ``R₀`` must not be a symmetry of
    the bias: turns about z leave naive Euler angles unchanged; the default :data:`DEFAULT_R0` is
    generic), and, being two-sample on halves, less powerful than the one-sample tests.
    """
    s = _sample(rotations)
    r0 = DEFAULT_R0 if r0 is None else r0
    if np.shape(r0) not in ((4,), (3, 3)):
        raise ValueError(f"r0 must be one rotation, shape (4,) or (3, 3), got {np.shape(r0)}")
    r0m = _Sample(np.asarray(r0, dtype=float)[None], min_n=1).m[0]
    h = s.n // 2
    if h < 2:
        raise ValueError("invariance_test needs at least 4 rotations")
    xa, xb = s.m[:h], s.m[h : 2 * h]
    left, right = r0m @ xb, xb @ r0m

    def ang(m):
        return np.arccos(np.clip((np.trace(m, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))

    d, p = _bonferroni(
        _ks2_columns(
            np.stack([ang(xa), xa[:, 2, 2], xa[:, 2, 2]], axis=1),
            np.stack([ang(left), left[:, 2, 2], right[:, 2, 2]], axis=1),
        )
    )
    return StatResult("invariance", d, p, alpha, s.n, "3 two-sample KS (X vs R₀X, XR₀), Bonferroni")


@lru_cache(maxsize=4)
def _scipy_reference(n: int, seed: int) -> np.ndarray:
    ref = _st.special_ortho_group.rvs(3, size=n, random_state=seed).reshape(n, 3, 3)
    ref.flags.writeable = False
    return ref


def two_sample_test(rotations, reference=None, seed: int = 0, alpha: float = ALPHA) -> StatResult:
    """Two-sample KS tests against an independent Haar sample, by default ``scipy.stats.special_ortho_group``.

    ``special_ortho_group`` builds a Haar rotation from Householder reflections of Gaussian vectors
    (Stewart 1980), an algorithm unrelated to both gems, so agreement is independent evidence.
    Ten two-sample KS tests (the angle and the nine entries), Bonferroni-combined. ``reference``
    (quaternions or matrices) replaces the scipy sample; otherwise ``N`` reference rotations are
    drawn with ``seed``. Blind to differences outside these ten marginals; the reference's own
    noise makes it less powerful than the one-sample tests.
    """
    s = _sample(rotations)
    if reference is None:
        ref = _sample(_scipy_reference(s.n, int(seed)))
    else:
        ref = _sample(reference)
    a, b = s.m.reshape(s.n, 9), ref.m.reshape(ref.n, 9)
    d, p = _bonferroni(_ks2_columns(np.column_stack([s.angle, a]), np.column_stack([ref.angle, b])))
    return StatResult("two-sample", d, p, alpha, s.n, "10 two-sample KS vs special_ortho_group, Bonferroni")


_TESTS = {
    "angle": angle_test,
    "weyl": weyl_test,
    "components": component_test,
    "axis": axis_test,
    "entries": entry_test,
    "bingham": bingham_test,
    "moments": moment_test,
    "invariance": invariance_test,
    "two-sample": two_sample_test,
}


def haar_battery(rotations, alpha: float = ALPHA, tests=None, r0=None, seed: int = 0) -> BatteryResult:
    """Run the Haar-uniformity tests on one sample and collect the results.

    Parameters
    ----------
    rotations : array_like, (..., 4) unit quaternions or (..., 3, 3) rotation matrices
        The sample, i.i.d. under the null hypothesis; batch axes are flattened (``N`` rotations).
    alpha : float
        Significance level of *each* test (default ``1e-3``). With ``k`` tests the chance that a
        correct sampler fails somewhere is at most ``k · alpha`` (about 1 % for the nine tests).
    tests : sequence of str, optional
        A subset of ``"angle", "weyl", "components", "axis", "entries", "bingham", "moments",
        "invariance", "two-sample"`` (default: all, in that order).
    r0 : rotation, optional
        The fixed rotation of the invariance test (default :data:`DEFAULT_R0`).
    seed : int
        Seed of the ``special_ortho_group`` reference sample of the two-sample test.

    Returns
    -------
    BatteryResult
        ``.passed``, ``.rejected``, ``.pvalues``, ``[name]`` for one :class:`StatResult`, and
        ``.table()`` for a printable summary.

    Notes
    -----
    What each test cannot see (its blind spot) is stated in its docstring. Against the classic
    mistakes with ``N = 10⁵``: a uniform angle (Arvo 1991) is rejected by everything that looks
    at the angle but not by the axis test; the normalised cube, naive Euler angles and the
    square-root-free subgroup map pass Bingham's second-moment test (their ``E[qqᵀ]`` is exactly
    ``I/4``) and are rejected by the angle, entry and fourth-moment tests; a Haar angle with a
    biased axis passes the angle and character tests and fails the axis test.
    """
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must lie in (0, 1), got {alpha!r}")
    names = list(_TESTS) if tests is None else list(tests)
    unknown = [t for t in names if t not in _TESTS]
    if unknown:
        raise ValueError(f"unknown tests {unknown}; choose from {list(_TESTS)}")
    s = _sample(rotations)
    results = []
    for name in names:
        fn = _TESTS[name]
        if name == "invariance":
            results.append(fn(s, r0=r0, alpha=alpha))
        elif name == "two-sample":
            results.append(fn(s, seed=seed, alpha=alpha))
        else:
            results.append(fn(s, alpha=alpha))
    return BatteryResult(tuple(results), alpha, s.n)
