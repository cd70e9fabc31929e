"""Nonuniform random point sets by warping the unit square (GG III, II.7, Shirley, pp. 80–83).

A *warp* is a deterministic map ``uv ↦ p`` from the unit square (or cube) onto a sampling domain
(a disk, a triangle, the sphere, a lobe of directions …) chosen so that a **uniform** ``uv`` gives
a point ``p`` with a **prescribed density**. All of Table 1 of the gem is here, each with its
density:

=======================  ==========================================  =================================
warp                      target (density w.r.t. area / solid angle)  inverse-CDF recipe (GG III, p. 81)
=======================  ==========================================  =================================
:func:`disk`              disk of radius R, ``1/(πR²)``               ``θ = 2πu, r = R√v``
:func:`annulus_sector`    ``r1 ≤ r ≤ r2, θ1 ≤ θ ≤ θ2``, constant     ``r = √(r1² + v(r2² − r1²))``
:func:`phong`             ``(n+1)/(2π) cosⁿθ`` on the hemisphere      ``cos θ = (1 − u)^{1/(n+1)}``
:func:`tent`              ``(1 − |x|)(1 − |y|)`` on ``[−1, 1]²``      piecewise square roots
:func:`triangle`          ``1/area`` on a triangle                    ``s = 1 − √(1 − u), t = (1 − s)v``
:func:`sphere`            ``1/(4π)`` on the unit sphere               ``cos θ = 1 − 2u, φ = 2πv``
:func:`sphere_sector`     ``1/((φ2 − φ1)(cos θ1 − cos θ2))``          ``cos θ`` and ``φ`` linear in u, v
:func:`ball`              ``3/(4πR³)`` in the ball                    sphere, and ``r = R w^{1/3}``
=======================  ==========================================  =================================

plus :func:`uniform_hemisphere` and :func:`cosine_hemisphere` (special cases), the Shirley–Chiu
:func:`concentric_disk` (a lower-distortion disk map, Shirley & Chiu 1997), the general 2-D method
:func:`conditional_2d` (marginal, then conditional; numerical inversion of the CDFs, with exact
implicit derivatives), :func:`frame_from_w` / :func:`to_world` (the gem's orthonormal frame about a
direction ψ), :func:`jittered_uv` (stratified input points), and :func:`area_factor` /
:func:`distortion` (the local area scale ``√det(JᵀJ)`` and anisotropy of a warp, by ``jax.jacfwd``).

**Deliberately wrong** variants, kept as negative controls for statistical tests:
:func:`disk_naive` (``r = Rv``: the points crowd the centre), :func:`book_hemisphere` (the text's
φ₂ = π: a quarter of the sphere) and ``conditional_2d(..., rule="book")`` (the text's conditional
``F(x, y)/F(x, d)``, wrong for non-separable densities).

Conventions: every warp takes ``uv`` of shape ``(..., 2)`` (``(..., 3)`` for :func:`ball`) with
values in ``[0, 1]``; batch axes lead; the functions are elementwise, so ``jit`` and ``vmap`` apply.
Directions are unit vectors ``(x, y, z)`` with θ measured from +z and φ from +x; angles in radians.
Values are checked when the arguments are concrete (``ValueError``); under ``jit`` points outside the
unit square give NaN or points outside the domain. Densities (the ``*_pdf`` functions) return 0
outside their domain.

References: Shirley (1992), GG III, II.7, pp. 80–83; Shirley & Chiu (1997), "A low distortion map between
disk and square", J. Graphics Tools 2(3); Shreider (1966), *The Monte Carlo Method*.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_trailing_shape, check_values, is_concrete

__all__ = [
    "jittered_uv",
    "disk",
    "disk_pdf",
    "disk_naive",
    "concentric_disk",
    "annulus_sector",
    "annulus_sector_pdf",
    "phong",
    "phong_pdf",
    "cosine_hemisphere",
    "uniform_hemisphere",
    "hemisphere_pdf",
    "book_hemisphere",
    "tent",
    "tent_pdf",
    "triangle",
    "triangle_st",
    "triangle_pdf",
    "sphere",
    "sphere_pdf",
    "sphere_sector",
    "sphere_sector_pdf",
    "ball",
    "ball_pdf",
    "conditional_2d",
    "frame_from_w",
    "to_world",
    "area_factor",
    "distortion",
    "ks_test",
    "grid_chi2_test",
]

_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------------
# helpers


def _unit(uv, k: int = 2, name: str = "uv") -> jax.Array:
    uv = as_float(uv, name)
    check_trailing_shape(uv, (k,), name)
    if is_concrete(uv) and uv.size:
        a = np.asarray(uv)
        if np.isnan(a).any():
            raise ValueError(f"{name} must lie in the unit {'square' if k == 2 else 'cube'} [0, 1]^{k}, got NaN")
        check_values(
            lambda x: (x >= 0) & (x <= 1),
            a,
            f"{name} must lie in the unit {'square' if k == 2 else 'cube'} [0, 1]^{k}, got values in [{a.min()}, {a.max()}]",
        )
    return uv


def _param(x, name: str, ok=None, what: str = "") -> jax.Array:
    x = as_float(x, name)
    if is_concrete(x) and x.size:
        if not np.all(np.isfinite(np.asarray(x))):
            raise ValueError(f"{name} must be finite{' and ' + what if what else ''}, got {np.asarray(x)}")
        if ok is not None:
            check_values(ok, x, f"{name} must be {what}, got {np.asarray(x)}")
    return x


def _check_span(lo, hi, name_lo: str, name_hi: str) -> None:
    # an angular range wider than a full turn covers points twice: the stated density would be wrong
    if is_concrete(lo, hi) and np.any(np.asarray(hi) - np.asarray(lo) > _TWO_PI * (1 + 1e-12)):
        raise ValueError(f"{name_hi} - {name_lo} must be at most 2 pi, got {np.asarray(hi) - np.asarray(lo)}")


def _concrete_pair(lo, hi, name_lo: str, name_hi: str) -> None:
    if is_concrete(lo, hi):
        a, b = np.asarray(lo), np.asarray(hi)
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ValueError(f"{name_lo} and {name_hi} must be finite, got {name_lo} = {a}, {name_hi} = {b}")
        if not np.all(a < b):
            raise ValueError(f"{name_lo} must be smaller than {name_hi}, got {name_lo} = {a}, {name_hi} = {b}")


def _sqrt0(s):
    """``√s`` for ``s ≥ 0`` whose gradient at ``s = 0`` is 0 instead of NaN/inf (double where)."""
    pos = s > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, s, 1.0)), 0.0)


def _direction(cos_t, sin_t, phi):
    return jnp.stack([sin_t * jnp.cos(phi), sin_t * jnp.sin(phi), cos_t], axis=-1)


def _polar(r, theta):
    return jnp.stack([r * jnp.cos(theta), r * jnp.sin(theta)], axis=-1)


def jittered_uv(key, n_per_axis: int, dtype=None) -> jax.Array:
    """Jittered (stratified) points of the unit square: one uniform point in each cell of an ``n × n`` grid.

    Parameters
    ----------
    key : jax.random key
    n_per_axis : int
        Cells per axis (a positive Python integer: it fixes the output shape).
    dtype : floating dtype, optional

    Returns
    -------
    uv : jax.Array, shape ``(n², 2)``
        Cell ``(i, j)`` (C order) contributes ``((i + U₁)/n, (j + U₂)/n)``.

    Notes
    -----
    Every warp of this module preserves measure up to a constant, so the image of each cell holds
    exactly the probability ``1/n²`` of the target density: the warped set is stratified too (the
    gem's reason for warping equidistributed points rather than rejecting, GG III, p. 80). The
    points are not independent, so i.i.d. goodness-of-fit tests do not apply to them.
    """
    if isinstance(n_per_axis, bool) or not isinstance(n_per_axis, (int, np.integer)) or n_per_axis < 1:
        raise ValueError(f"n_per_axis must be a positive integer, got {n_per_axis!r}")
    n = int(n_per_axis)
    dt = jnp.result_type(float) if dtype is None else dtype
    g = jnp.stack(jnp.meshgrid(jnp.arange(n, dtype=dt), jnp.arange(n, dtype=dt), indexing="ij"), -1).reshape(-1, 2)
    return (g + jax.random.uniform(key, (n * n, 2), dt)) / n


# --------------------------------------------------------------------------------------------
# disks


def disk(uv, radius=1.0) -> jax.Array:
    """Uniform points of a disk by the gem's polar warp ``θ = 2πu, r = R√v`` (GG III, p. 81).

    Parameters
    ----------
    uv : array_like, shape ``(..., 2)``, values in ``[0, 1]``
    radius : float or array broadcastable to the batch shape, > 0

    Returns
    -------
    xy : jax.Array, shape ``(..., 2)``
        Points of the disk, density ``1/(πR²)`` (:func:`disk_pdf`) when ``uv`` is uniform.

    Notes
    -----
    The area element is ``r dr dθ``: the CDF of ``r`` is ``r²/R²``, whose inverse is ``R√v``. The
    Jacobian determinant of ``uv ↦ xy`` is the constant ``πR²``; at ``v = 0`` (the centre of the
    disk) its factors are ``∞ · 0`` and autodiff gives NaN there (a set of measure zero).
    """
    uv = _unit(uv)
    radius = _param(radius, "radius", lambda r: r > 0, "positive")
    return _polar(radius * jnp.sqrt(uv[..., 1]), _TWO_PI * uv[..., 0])


def disk_pdf(xy, radius=1.0) -> jax.Array:
    """Uniform density of the disk of radius R, ``1/(πR²)`` inside, 0 outside; ``xy`` of shape ``(..., 2)``.

    ``radius`` must be finite and positive (``ValueError`` outside ``jit``); under ``jit`` it is not checked:
    a negative radius then gives the density of the disk of radius ``|R|``, 0 gives inf at the origin.
    """
    xy = as_float(xy, "xy")
    check_trailing_shape(xy, (2,), "xy")
    radius = _param(radius, "radius", lambda r: r > 0, "positive")
    inside = jnp.sum(xy * xy, axis=-1) <= radius * radius * (1 + 4 * jnp.finfo(xy.dtype).eps)
    return jnp.where(inside, 1.0 / (jnp.pi * radius * radius), 0.0).astype(xy.dtype)


def disk_naive(uv, radius=1.0) -> jax.Array:
    """**Deliberately wrong** disk warp ``θ = 2πu, r = Rv`` (no square root): a negative control.

    Its radius is uniform, so the density of the points is ``1/(2πRr)``, infinite at the centre.
    Same shapes as :func:`disk`.
    """
    uv = _unit(uv)
    radius = _param(radius, "radius", lambda r: r > 0, "positive")
    return _polar(radius * uv[..., 1], _TWO_PI * uv[..., 0])


def concentric_disk(uv, radius=1.0) -> jax.Array:
    """Shirley and Chiu's concentric map of the square onto the disk (1997), uniform and low-distortion.

    Parameters
    ----------
    uv : array_like, shape ``(..., 2)``, values in ``[0, 1]``
    radius : float, > 0

    Returns
    -------
    xy : jax.Array, shape ``(..., 2)``, density ``1/(πR²)`` for uniform ``uv``.

    Notes
    -----
    With ``a = 2u − 1, b = 2v − 1``, concentric squares ``max(|a|, |b|) = ρ`` go to concentric
    circles ``r = Rρ``: where ``|a| > |b|``, ``r = Ra`` and ``φ = (π/4)(b/a)``; otherwise ``r = Rb``
    and ``φ = π/2 − (π/4)(a/b)`` (the sign of ``r`` picks the opposite quadrant). The Jacobian
    determinant is again ``πR²`` everywhere, but the map keeps the strata's aspect ratio bounded
    (:func:`distortion` at most about 2.43, against the polar map's unbounded value near the centre). It is
    continuous, and smooth inside each of the four triangles; the centre ``uv = (½, ½)`` maps to 0.
    """
    uv = _unit(uv)
    radius = _param(radius, "radius", lambda r: r > 0, "positive")
    a, b = 2.0 * uv[..., 0] - 1.0, 2.0 * uv[..., 1] - 1.0
    first = jnp.abs(a) > jnp.abs(b)
    a_safe = jnp.where(a == 0, 1.0, a)
    b_safe = jnp.where(b == 0, 1.0, b)
    r = jnp.where(first, a, b)
    phi = jnp.where(first, (jnp.pi / 4) * (b / a_safe), jnp.pi / 2 - (jnp.pi / 4) * (a / b_safe))
    return _polar(radius * r, phi)


def annulus_sector(uv, r1, r2, theta1, theta2) -> jax.Array:
    """Uniform points of the sector ``r1 ≤ r ≤ r2``, ``θ1 ≤ θ ≤ θ2`` of an annulus (GG III, p. 81).

    Parameters
    ----------
    uv : array_like, shape ``(..., 2)``, values in ``[0, 1]``
    r1, r2 : float, ``0 ≤ r1 < r2``
    theta1, theta2 : float (radians), ``theta1 < theta2 ≤ theta1 + 2π``

    Returns
    -------
    xy : jax.Array, shape ``(..., 2)``, density :func:`annulus_sector_pdf`
        ``θ = θ1 + u(θ2 − θ1)``, ``r = √(r1² + v(r2² − r1²))``.
    """
    uv = _unit(uv)
    r1 = _param(r1, "r1", lambda r: r >= 0, "non-negative")
    r2, theta1, theta2 = as_float(r2, "r2"), as_float(theta1, "theta1"), as_float(theta2, "theta2")
    _concrete_pair(r1, r2, "r1", "r2")
    _concrete_pair(theta1, theta2, "theta1", "theta2")
    _check_span(theta1, theta2, "theta1", "theta2")
    r = jnp.sqrt(r1 * r1 + uv[..., 1] * (r2 * r2 - r1 * r1))
    return _polar(r, theta1 + uv[..., 0] * (theta2 - theta1))


def annulus_sector_pdf(xy, r1, r2, theta1, theta2) -> jax.Array:
    """``2/((θ2 − θ1)(r2² − r1²))`` inside the sector (angles compared modulo 2π from θ1), 0 outside."""
    xy = as_float(xy, "xy")
    check_trailing_shape(xy, (2,), "xy")
    r = jnp.linalg.norm(xy, axis=-1)
    th = theta1 + jnp.mod(jnp.arctan2(xy[..., 1], xy[..., 0]) - theta1, _TWO_PI)
    tol = 4 * jnp.finfo(xy.dtype).eps
    inside = (r >= r1 * (1 - tol)) & (r <= r2 * (1 + tol)) & ((th <= theta2 + tol * 10) | (theta2 - theta1 >= _TWO_PI))
    return jnp.where(inside, 2.0 / ((theta2 - theta1) * (r2 * r2 - r1 * r1)), 0.0).astype(xy.dtype)


# --------------------------------------------------------------------------------------------
# directions


def phong(uv, n) -> jax.Array:
    """Directions about +z with the Phong density ``(n + 1)/(2π) cosⁿθ`` (GG III, p. 81, Eq. (6)).

    Parameters
    ----------
    uv : array_like, shape ``(..., 2)``, values in ``[0, 1]``
    n : float or array broadcastable to the batch shape, ``n > −1`` (0: uniform hemisphere, 1: cosine)
        Differentiable: ``jax.grad`` with respect to ``n`` gives reparameterisation gradients.

    Returns
    -------
    d : jax.Array, shape ``(..., 3)``, unit vectors with ``z = cos θ ≥ 0``; ``θ = arccos((1 − u)^{1/(n+1)})``,
        ``φ = 2πv``.

    Notes
    -----
    ``cos θ`` is computed as ``1 − w`` with ``w = −expm1(log1p(−u)/(n + 1))`` and ``sin θ = √(w(2 − w))``,
    accurate for small θ (large n). At ``u = 1`` (θ = π/2) and ``u = 0`` (the pole) the outputs and the
    gradients with respect to ``n`` are finite (the derivative in ``u`` at the pole is infinite; there it is
    reported as 0).
    """
    uv = _unit(uv)
    n = _param(n, "n", lambda x: x > -1, "greater than -1")
    u = uv[..., 0]
    pos = u < 1
    w = jnp.where(pos, -jnp.expm1(jnp.log1p(-jnp.where(pos, u, 0.0)) / (n + 1.0)), 1.0)
    return _direction(1.0 - w, _sqrt0(w * (2.0 - w)), _TWO_PI * uv[..., 1])


def phong_pdf(d, n) -> jax.Array:
    """Phong density ``(n + 1)/(2π) cosⁿθ`` of directions ``d`` (``(..., 3)``, unit) per steradian; 0 below the horizon.

    ``n`` must be finite and ``> −1`` (``ValueError`` otherwise, outside ``jit``); under ``jit`` it is not
    checked and ``n ≤ −1`` gives a negative or zero "density" (not normalisable).
    """
    d = as_float(d, "d")
    check_trailing_shape(d, (3,), "d")
    _param(n, "n", lambda x: x > -1, "greater than -1")  # check only: n keeps its (weak) type below
    z = d[..., 2]
    pos = z > 0
    return jnp.where(pos, (n + 1.0) / _TWO_PI * jnp.where(pos, z, 1.0) ** n, 0.0).astype(d.dtype)


def cosine_hemisphere(uv) -> jax.Array:
    """Cosine-weighted directions about +z, density ``cos θ/π``: :func:`phong` with ``n = 1`` (GG III, p. 81)."""
    return phong(uv, 1.0)


def sphere(uv) -> jax.Array:
    """Uniform points of the unit sphere, ``cos θ = 1 − 2u``, ``φ = 2πv`` (density ``1/(4π)``, GG III, p. 81).

    Returns ``(..., 3)`` unit vectors; ``sin θ = 2√(u(1 − u))`` avoids cancellation near the poles.
    """
    uv = _unit(uv)
    u = uv[..., 0]
    return _direction(1.0 - 2.0 * u, 2.0 * _sqrt0(u * (1.0 - u)), _TWO_PI * uv[..., 1])


def sphere_pdf(d) -> jax.Array:
    """``1/(4π)`` per steradian for every direction ``d`` of shape ``(..., 3)``."""
    d = as_float(d, "d")
    check_trailing_shape(d, (3,), "d")
    return jnp.full(d.shape[:-1], 1.0 / (4.0 * math.pi), d.dtype)


def sphere_sector(uv, theta1, theta2, phi1, phi2) -> jax.Array:
    """Uniform directions of the sector ``θ1 ≤ θ ≤ θ2``, ``φ1 ≤ φ ≤ φ2`` of the unit sphere (GG III, p. 81).

    Parameters
    ----------
    uv : array_like, shape ``(..., 2)``, values in ``[0, 1]``
    theta1, theta2 : float, ``0 ≤ θ1 < θ2 ≤ π`` (polar angle from +z)
    phi1, phi2 : float, ``φ1 < φ2 ≤ φ1 + 2π`` (azimuth from +x; ``φ2 − φ1 = 2π`` for a full zone)

    Returns
    -------
    d : jax.Array, shape ``(..., 3)``; ``cos θ = cos θ1 + u(cos θ2 − cos θ1)``, ``φ = φ1 + v(φ2 − φ1)``,
        density ``1/((φ2 − φ1)(cos θ1 − cos θ2))`` (:func:`sphere_sector_pdf`).
    """
    uv = _unit(uv)
    theta1, theta2 = as_float(theta1, "theta1"), as_float(theta2, "theta2")
    phi1, phi2 = as_float(phi1, "phi1"), as_float(phi2, "phi2")
    _concrete_pair(theta1, theta2, "theta1", "theta2")
    _concrete_pair(phi1, phi2, "phi1", "phi2")
    _check_span(phi1, phi2, "phi1", "phi2")
    if is_concrete(theta1, theta2) and (np.any(np.asarray(theta1) < 0) or np.any(np.asarray(theta2) > math.pi + 1e-12)):
        raise ValueError(f"the polar angles must lie in [0, pi], got theta1 = {np.asarray(theta1)}, theta2 = {np.asarray(theta2)}")
    c1, c2 = jnp.cos(theta1), jnp.cos(theta2)
    c = c1 + uv[..., 0] * (c2 - c1)
    return _direction(c, _sqrt0((1.0 - c) * (1.0 + c)), phi1 + uv[..., 1] * (phi2 - phi1))


def sphere_sector_pdf(d, theta1, theta2, phi1, phi2) -> jax.Array:
    """``1/((φ2 − φ1)(cos θ1 − cos θ2))`` per steradian inside the sector, 0 outside (``d``: ``(..., 3)``)."""
    d = as_float(d, "d")
    check_trailing_shape(d, (3,), "d")
    tol = 16 * jnp.finfo(d.dtype).eps
    th = jnp.arccos(jnp.clip(d[..., 2], -1.0, 1.0))
    ph = phi1 + jnp.mod(jnp.arctan2(d[..., 1], d[..., 0]) - phi1, _TWO_PI)
    full = (phi2 - phi1) >= _TWO_PI * (1 - tol)
    inside = (th >= theta1 - 1e3 * tol) & (th <= theta2 + 1e3 * tol) & (full | (ph <= phi2 + 1e3 * tol))
    return jnp.where(inside, 1.0 / ((phi2 - phi1) * (jnp.cos(theta1) - jnp.cos(theta2))), 0.0).astype(d.dtype)


def uniform_hemisphere(uv) -> jax.Array:
    """Uniform directions of the hemisphere ``z ≥ 0``: the sector ``θ ∈ [0, π/2]``, ``φ ∈ [0, 2π]`` (density ``1/(2π)``).

    The gem's text (p. 80) says φ₂ = π, which covers only a quarter of the sphere: see :func:`book_hemisphere`.
    """
    return sphere_sector(uv, 0.0, math.pi / 2, 0.0, _TWO_PI)


def book_hemisphere(uv) -> jax.Array:
    """**Deliberately wrong**: the hemisphere recipe as printed (φ₂ = π), a negative control.

    It gives uniform points of the quarter sphere ``z ≥ 0, y ≥ 0`` (solid angle π, density ``1/π``), not of the
    hemisphere.
    """
    return sphere_sector(uv, 0.0, math.pi / 2, 0.0, math.pi)


def hemisphere_pdf(d) -> jax.Array:
    """Uniform hemisphere density ``1/(2π)`` for ``z ≥ 0``, 0 below (``d``: ``(..., 3)``)."""
    d = as_float(d, "d")
    check_trailing_shape(d, (3,), "d")
    return jnp.where(d[..., 2] >= 0, 1.0 / _TWO_PI, 0.0).astype(d.dtype)


# --------------------------------------------------------------------------------------------
# filters, triangles, balls


def tent(uv) -> jax.Array:
    """Points of ``[−1, 1]²`` with the separable tent (triangle-filter) density ``(1 − |x|)(1 − |y|)`` (GG III, p. 81).

    Each coordinate is ``−1 + √(2u)`` for ``u < ½`` and ``1 − √(2(1 − u))`` otherwise: the inverse of
    the tent's CDF ``(1 + x)²/2`` (``x ≤ 0``), ``1 − (1 − x)²/2`` (``x ≥ 0``). Returns ``(..., 2)``.
    """
    uv = _unit(uv)
    lo = uv < 0.5
    return jnp.where(lo, -1.0 + _sqrt0(2.0 * uv), 1.0 - _sqrt0(2.0 * (1.0 - uv)))


def tent_pdf(xy) -> jax.Array:
    """``(1 − |x|)(1 − |y|)`` on ``[−1, 1]²``, 0 outside (``xy``: ``(..., 2)``)."""
    xy = as_float(xy, "xy")
    check_trailing_shape(xy, (2,), "xy")
    return jnp.prod(jnp.clip(1.0 - jnp.abs(xy), 0.0, None), axis=-1)


def triangle_st(uv) -> jax.Array:
    """Barycentric-type coordinates ``(s, t)``, ``s = 1 − √(1 − u)``, ``t = (1 − s)v``, uniform on ``s, t ≥ 0, s + t ≤ 1``.

    The density of ``(s, t)`` is the constant 2 (GG III, p. 81). Returns ``(..., 2)``.
    """
    uv = _unit(uv)
    q = jnp.sqrt(1.0 - uv[..., 0])
    return jnp.stack([1.0 - q, q * uv[..., 1]], axis=-1)


def triangle(uv, a0, a1, a2) -> jax.Array:
    """Uniform points of the triangle ``a0 a1 a2``: ``a = a0 + s(a1 − a0) + t(a2 − a0)`` (GG III, p. 81).

    Parameters
    ----------
    uv : array_like, shape ``(..., 2)``, values in ``[0, 1]``
    a0, a1, a2 : array_like, shape ``(d,)`` (any dimension ``d ≥ 2``), the vertices

    Returns
    -------
    p : jax.Array, shape ``(..., d)``, density ``1/area`` (:func:`triangle_pdf`). A degenerate
        triangle gives points on its segment (no error; its density is undefined).
    """
    st = triangle_st(uv)
    a0, a1, a2 = (as_float(a, n) for a, n in ((a0, "a0"), (a1, "a1"), (a2, "a2")))
    if not (a0.shape == a1.shape == a2.shape and a0.ndim == 1):
        raise ValueError(f"the vertices must be three vectors of the same shape (d,), got {a0.shape}, {a1.shape}, {a2.shape}")
    if is_concrete(a0, a1, a2) and not all(np.all(np.isfinite(np.asarray(a))) for a in (a0, a1, a2)):
        raise ValueError("the vertices must be finite")
    return a0 + st[..., :1] * (a1 - a0) + st[..., 1:] * (a2 - a0)


def _triangle_area(a0, a1, a2):
    e1, e2 = a1 - a0, a2 - a0
    gram = jnp.dot(e1, e1) * jnp.dot(e2, e2) - jnp.dot(e1, e2) ** 2
    return 0.5 * jnp.sqrt(jnp.maximum(gram, 0.0))


def triangle_pdf(p, a0, a1, a2) -> jax.Array:
    """``1/area`` for points ``p`` (``(..., d)``) of the triangle (barycentric test with a small tolerance), 0 elsewhere.

    The vertices must be three vectors of one shape ``(d,)`` and ``p`` must end in ``d`` (``ValueError``, inside
    ``jit`` too: shapes are static); finite vertices are checked outside ``jit`` only. A degenerate triangle
    has no density (the result is then inf or NaN).
    """
    p = as_float(p, "p")
    a0, a1, a2 = (as_float(a, n) for a, n in ((a0, "a0"), (a1, "a1"), (a2, "a2")))
    if not (a0.shape == a1.shape == a2.shape and a0.ndim == 1):
        raise ValueError(f"the vertices must be three vectors of the same shape (d,), got {a0.shape}, {a1.shape}, {a2.shape}")
    check_trailing_shape(p, a0.shape, "p")
    if is_concrete(a0, a1, a2) and not all(np.all(np.isfinite(np.asarray(a))) for a in (a0, a1, a2)):
        raise ValueError("the vertices must be finite")
    e1, e2, q = a1 - a0, a2 - a0, p - a0
    g = jnp.array([[jnp.dot(e1, e1), jnp.dot(e1, e2)], [jnp.dot(e1, e2), jnp.dot(e2, e2)]])
    st = jnp.linalg.solve(g, jnp.stack([q @ e1, q @ e2], axis=-1)[..., None])[..., 0]
    tol = 64 * jnp.finfo(p.dtype).eps
    inside = (st[..., 0] >= -tol) & (st[..., 1] >= -tol) & (st.sum(-1) <= 1 + tol)
    return jnp.where(inside, 1.0 / _triangle_area(a0, a1, a2), 0.0).astype(p.dtype)


def ball(uvw, radius=1.0) -> jax.Array:
    """Uniform points of the ball of radius R: a uniform direction times ``r = R w^{1/3}`` (GG III, p. 81).

    Parameters
    ----------
    uvw : array_like, shape ``(..., 3)``, values in ``[0, 1]``
    radius : float, > 0

    Returns
    -------
    p : jax.Array, shape ``(..., 3)``, density ``3/(4πR³)`` (:func:`ball_pdf`). (The gem's table writes the
        radial domain as "R ∈ [0, R]"; it means r ∈ [0, R].)
    """
    uvw = _unit(uvw, 3, "uvw")
    radius = _param(radius, "radius", lambda r: r > 0, "positive")
    return radius * jnp.cbrt(uvw[..., 2:]) * sphere(uvw[..., :2])


def ball_pdf(p, radius=1.0) -> jax.Array:
    """``3/(4πR³)`` inside the ball of radius R, 0 outside (``p``: ``(..., 3)``).

    ``radius`` must be finite and positive (``ValueError`` outside ``jit``); under ``jit`` a negative radius
    gives a negative "density".
    """
    p = as_float(p, "p")
    check_trailing_shape(p, (3,), "p")
    _param(radius, "radius", lambda r: r > 0, "positive")  # check only: radius keeps its (weak) type below
    inside = jnp.sum(p * p, -1) <= radius * radius * (1 + 8 * jnp.finfo(p.dtype).eps)
    return jnp.where(inside, 3.0 / (4.0 * math.pi * radius**3), 0.0).astype(p.dtype)


# --------------------------------------------------------------------------------------------
# the general 2-D method


def _bisect(fn, target, lo, hi, iters):
    """Solve the increasing ``fn(x) = target`` on ``[lo, hi]`` elementwise by ``iters`` halvings."""

    def body(_, bounds):
        a, b = bounds
        m = 0.5 * (a + b)
        below = fn(m) < target
        return jnp.where(below, m, a), jnp.where(below, b, m)

    a, b = jax.lax.fori_loop(0, iters, body, (lo, hi))
    return 0.5 * (a + b)


def conditional_2d(density: Callable, uv, box=(0.0, 1.0, 0.0, 1.0), rule: str = "correct", order: int = 16) -> jax.Array:
    """Warp ``uv`` to the density ``f(x, y)`` on a box by the 2-D inverse-CDF method (GG III, p. 82, corrected).

    First ``x`` from the marginal ``F_X(x) = ∫_a^x ∫_c^d f / ∫_a^b ∫_c^d f = u``, then ``y`` from the
    **conditional** CDF ``G(y | x) = ∫_c^y f(x, y') dy' / ∫_c^d f(x, y') dy' = v``.

    Parameters
    ----------
    density : callable ``f(x, y)``
        Non-negative, elementwise on broadcast arrays, written with ``jax.numpy``; need not be normalised.
        It is not checked: a negative density gives points that are not from any law, and a density
        that vanishes on the whole box gives NaN.
    uv : array_like, shape ``(..., 2)``, values in ``[0, 1]``
    box : (a, b, c, d)
        The domain ``[a, b] × [c, d]`` (Python floats).
    rule : ``"correct"`` or ``"book"``
        ``"book"`` uses the gem's printed conditional ``F(x, y)/F(x, d)`` with ``F(x, y) = ∫_c^y ∫_a^x f``:
        right for separable densities only (a negative control for the others).
    order : int
        Gauss–Legendre points per axis (exact for polynomial densities of degree < 2·order).

    Returns
    -------
    xy : jax.Array, shape ``(..., 2)``

    Notes
    -----
    The CDFs have no inverse in closed form in general (the gem: "numerical methods will suffice",
    p. 82): each is inverted by bisection to the float's precision, then one Newton step is taken
    whose derivative is the implicit-function one, ``∂x/∂u = 1/f_X(x)``, ``∂y/∂(x, v) =
    (−∂G/∂x, 1)/g(y | x)``. So ``jax.jacfwd`` of this function is the exact Jacobian of the warp and
    ``|det J| · f(x, y)/Z = 1`` can be checked by autodiff, as for the closed-form warps.

    The work is one jitted computation with ``density``, ``box``, ``rule`` and ``order`` as static arguments: pass
    the same function object again to reuse the compilation (a new ``lambda`` compiles anew). Cost per point:
    about ``2 · (nmant + 4)`` bisection steps, each an ``order × order`` quadrature.
    """
    if rule not in ("correct", "book"):
        raise ValueError(f"rule must be 'correct' or 'book', got {rule!r}")
    box = tuple(float(t) for t in box)
    if len(box) != 4 or not (np.all(np.isfinite(box)) and box[0] < box[1] and box[2] < box[3]):
        raise ValueError(f"box must be (a, b, c, d), finite, with a < b and c < d, got {box}")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise ValueError(f"order must be a positive integer, got {order!r}")
    return _conditional_2d(density, _unit(uv), box, rule, int(order))


def _clip(x, lo, hi):
    # the value clipped to [lo, hi], the derivative always that of x (straight through): the Newton step's
    # implicit-function derivative stays right when rounding puts x a hair outside the box at u or v = 0 or 1
    return x + jax.lax.stop_gradient(jnp.clip(x, lo, hi) - x)


@partial(jax.jit, static_argnums=(0, 2, 3, 4))
def _conditional_2d(density, uv, box, rule, order):
    a, b, c, d = box
    dt = uv.dtype
    nodes, weights = np.polynomial.legendre.leggauss(int(order))
    g01 = jnp.asarray((nodes + 1.0) / 2.0, dt)  # nodes on [0, 1]
    w01 = jnp.asarray(weights / 2.0, dt)
    iters = int(jnp.finfo(dt).nmant) + 4

    def integral(fn, lo, hi):
        # ∫_lo^hi fn(s) ds by Gauss-Legendre; lo, hi broadcast (...), fn maps (..., k) -> (..., k)
        s = lo[..., None] + (hi - lo)[..., None] * g01
        return (hi - lo) * jnp.sum(w01 * fn(s), axis=-1)

    def inner_y(x, y0, y1):  # ∫_{y0}^{y1} f(x, y) dy, x of shape (...)
        return integral(lambda s: density(x[..., None], s), y0, y1)

    def inner_x(y, x0, x1):  # ∫_{x0}^{x1} f(x, y) dx
        return integral(lambda s: density(s, y[..., None]), x0, x1)

    def marg(x):  # ∫_c^d f(x, y) dy for x of any shape
        return integral(lambda s: density(x[..., None], s), jnp.full_like(x, c), jnp.full_like(x, d))

    def cdf_x(x):  # ∫_a^x marg
        s = a + (x - a)[..., None] * g01
        return (x - a) * jnp.sum(w01 * marg(s), axis=-1)

    u, v = uv[..., 0], uv[..., 1]
    lo_x, hi_x = jnp.full_like(u, a), jnp.full_like(u, b)
    lo_y, hi_y = jnp.full_like(u, c), jnp.full_like(u, d)
    z = cdf_x(jnp.asarray(b, dt))
    us = jax.lax.stop_gradient(u)
    x0 = jax.lax.stop_gradient(_bisect(lambda x: cdf_x(x) / z, us, lo_x, hi_x, iters))
    x = _clip(x0 - (cdf_x(x0) / z - u) / jax.lax.stop_gradient(marg(x0) / z), a, b)

    vs = jax.lax.stop_gradient(v)
    xs = jax.lax.stop_gradient(x)
    if rule == "correct":

        def cond(y, xx):
            return inner_y(xx, jnp.full_like(y, c), y) / inner_y(xx, lo_y, hi_y)

        def cond_density(y, xx):
            return density(xx, y) / inner_y(xx, lo_y, hi_y)
    else:

        def big_f(xx, y):  # ∫_c^y ∫_a^xx f
            s = c + (y - c)[..., None] * g01
            return (y - c) * jnp.sum(w01 * inner_x(s, jnp.full_like(s, a), jnp.broadcast_to(xx[..., None], s.shape)), axis=-1)

        def cond(y, xx):
            return big_f(xx, y) / big_f(xx, hi_y)

        def cond_density(y, xx):
            return inner_x(y, jnp.full_like(y, a), xx) / big_f(xx, hi_y)

    y0 = jax.lax.stop_gradient(_bisect(lambda y: cond(y, xs), vs, lo_y, hi_y, iters))
    y = _clip(y0 - (cond(y0, x) - v) / jax.lax.stop_gradient(cond_density(y0, xs)), c, d)
    return jnp.stack([x, y], axis=-1)


# --------------------------------------------------------------------------------------------
# frames


def frame_from_w(psi) -> jax.Array:
    """The gem's orthonormal frame ``[u v w]`` (columns) with ``w = ψ/|ψ|`` (GG III, p. 83).

    Parameters
    ----------
    psi : array_like, shape ``(..., 3)``, non-zero

    Returns
    -------
    R : jax.Array, shape ``(..., 3, 3)``, a rotation whose columns are ``u, v, w``: ``t`` is ``w`` with
        its smallest-magnitude component (the first one on ties) set to 1, ``u = t × w/|t × w|``,
        ``v = w × u``. ``R @ a`` expresses a direction ``a`` given about +z about ψ.

    Notes
    -----
    ``t`` is never parallel to ``w``: the changed component has ``|w_k| ≤ 1/√3 < 1``, and if ``t = λw``
    the untouched components force ``λ = 1`` (some of them are non-zero since ``|w_k| < 1``), hence
    ``w_k = 1``, a contradiction. Right-handed: ``u × v = u × (w × u) = w``. ``ψ`` is scaled by its
    largest component before it is normalised, so any finite non-zero ψ works in float32 too. ``ψ = 0``
    or a non-finite ψ raises when concrete and gives NaN under ``jit``.
    """
    psi = as_float(psi, "psi")
    check_trailing_shape(psi, (3,), "psi")
    if is_concrete(psi) and psi.size:
        a = np.asarray(psi)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"psi must be finite, got {a if a.ndim == 1 else 'non-finite entries'}")
        if np.any(np.all(a == 0, axis=-1)):
            raise ValueError("psi must be a non-zero vector")
    # scale by the largest component first: |psi| neither overflows (1e30 in float32) nor underflows
    # (in two factors 1/√m: XLA divides by multiplying with a reciprocal, and 1/3e38 is subnormal in float32)
    s = jax.lax.rsqrt(jnp.max(jnp.abs(psi), axis=-1, keepdims=True))
    psi = (psi * s) * s
    w = psi / jnp.linalg.norm(psi, axis=-1, keepdims=True)
    k = jnp.argmin(jnp.abs(w), axis=-1)
    t = jnp.where(jax.nn.one_hot(k, 3, dtype=bool), 1.0, w)
    u = jnp.cross(t, w)
    u = u / jnp.linalg.norm(u, axis=-1, keepdims=True)
    v = jnp.cross(w, u)
    return jnp.stack([u, v, w], axis=-1)


def to_world(dirs, psi) -> jax.Array:
    """Directions ``dirs`` (``(..., 3)``, given about +z) re-expressed about ψ: ``a' = R a``, R from :func:`frame_from_w`."""
    dirs = as_float(dirs, "dirs")
    check_trailing_shape(dirs, (3,), "dirs")
    r = frame_from_w(psi)
    return jnp.einsum("...ij,...j->...i", r, dirs)


# --------------------------------------------------------------------------------------------
# Jacobians


def _jac(fn, uv):
    # the Jacobian and the value of fn at each point, from one trace of fn (the value rides along as aux)
    uv = jnp.asarray(uv)
    flat = uv.reshape(-1, uv.shape[-1])

    def one(p):
        y = fn(p[None])[0]
        return y, y

    jac, val = jax.vmap(jax.jacfwd(one, has_aux=True))(flat)
    return jac, uv.shape[:-1], val.reshape(uv.shape[:-1] + val.shape[-1:])


def _det(m):
    # closed-form determinants of 2 x 2 and 3 x 3 matrices (much cheaper to compile than an LU factorisation)
    if m.shape[-2:] == (2, 2):
        return m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    if m.shape[-2:] == (3, 3):
        return jnp.sum(m[..., 0] * jnp.cross(m[..., 1], m[..., 2]), axis=-1)
    return jnp.linalg.det(m)


def area_factor(fn: Callable, uv, with_value: bool = False):
    """The local volume scale ``√det(JᵀJ)`` of a warp ``fn`` at the points ``uv`` (``|det J|`` for square J).

    Parameters
    ----------
    fn : callable mapping ``(N, k)`` points to ``(N, m)`` points, ``m ≥ k`` (a warp of this module)
    uv : array, shape ``(..., k)``

    Returns
    -------
    jax.Array, shape ``(...)``. By the change of variables, a warp produces the density ``p`` (per unit
    of area, volume or solid angle of its image) exactly when ``area_factor(fn, uv) · p(fn(uv)) = 1``.
    With ``with_value=True``, the pair ``(factor, fn(uv))``, both from one trace of ``fn`` (half the
    compilation of calling ``fn`` again).
    """
    jac, batch, val = _jac(fn, uv)
    if jac.shape[-2] == jac.shape[-1]:
        fac = jnp.abs(_det(jac)).reshape(batch)
    else:
        fac = jnp.sqrt(_det(jnp.swapaxes(jac, -1, -2) @ jac)).reshape(batch)
    return (fac, val) if with_value else fac


def distortion(fn: Callable, uv) -> jax.Array:
    """Anisotropy ``σ_max/σ_min`` of the Jacobian of a 2-D warp: how much a small square cell is stretched.

    1 for a conformal (shape-preserving) map; the polar disk map reaches ``1/(4πv)`` near the centre,
    the concentric map stays below about 2.43. Shape ``(...)`` for ``uv`` of shape ``(..., 2)``.
    """
    jac, batch, _ = _jac(fn, uv)
    if jac.shape[-1] != 2:
        s = jnp.linalg.svd(jac, compute_uv=False)
        return (s[..., 0] / s[..., -1]).reshape(batch)
    # σ² are the eigenvalues of the 2 x 2 Gram matrix [[a, b], [b, c]]: σ_max/σ_min = λ_max/√det
    g = jnp.swapaxes(jac, -1, -2) @ jac
    a, b, c = g[..., 0, 0], g[..., 0, 1], g[..., 1, 1]
    lam = 0.5 * (a + c) + jnp.sqrt(0.25 * (a - c) ** 2 + b * b)
    return (lam / jnp.sqrt(a * c - b * b)).reshape(batch)


# --------------------------------------------------------------------------------------------
# goodness of fit in the warp's own coordinates


def ks_test(x, cdf: Callable, name: str = "ks", alpha: float | None = None):
    """One-sample two-sided Kolmogorov–Smirnov test of ``x`` (flattened) against ``cdf`` (a NumPy function).

    Returns a :class:`gems.stats.StatResult` (``.passed`` at level ``alpha``, default ``gems.stats.ALPHA``
    = 1e-3). Null: ``x`` is an i.i.d. sample with CDF ``cdf``; computed in float64 with
    ``scipy.stats.kstest`` (exact law of the statistic).
    """
    from scipy import stats as st

    from gems import stats

    alpha = stats.ALPHA if alpha is None else alpha
    if np.size(x) == 0:
        raise ValueError("ks_test needs a non-empty sample")
    r = st.kstest(np.asarray(x, np.float64).ravel(), cdf)
    return stats.StatResult(name, float(r.statistic), float(r.pvalue), alpha, int(np.size(x)), "KS vs the stated CDF")


def grid_chi2_test(coords, bins: int = 8, name: str = "chi2", alpha: float | None = None):
    """Pearson χ² test that points ``coords`` (``(N, k)``, values in ``[0, 1]``) are uniform on the unit cube.

    The cube is cut into ``bins^k`` equal cells; null: i.i.d. uniform (then each cell's count is
    multinomial with equal probabilities), ``scipy.stats.chisquare`` with ``bins^k − 1`` degrees of
    freedom. Map a warp's output through the target's CDFs (marginal, then conditional) first: the
    test then checks the joint law, dependence included. Needs about 5 points a cell or more.
    """
    from scipy import stats as st

    from gems import stats

    alpha = stats.ALPHA if alpha is None else alpha
    c = np.asarray(coords, np.float64)
    c = c.reshape(len(c), -1)
    if not (c.size and np.all((c >= 0) & (c <= 1))):  # NaN fails the comparison too
        raise ValueError("grid_chi2_test needs a non-empty array of coordinates in [0, 1] (map the points through the CDFs first)")
    n, k = c.shape
    idx = np.clip(np.floor(c * bins).astype(np.int64), 0, bins - 1)
    flat = np.ravel_multi_index(tuple(idx.T), (bins,) * k)
    counts = np.bincount(flat, minlength=bins**k)
    r = st.chisquare(counts)
    return stats.StatResult(name, float(r.statistic), float(r.pvalue), alpha, n, f"χ²({bins**k - 1}), equal cells")
