"""Superquadric ellipsoids and toroids: geometry, volume, second moments and inertia tensors.

Barr's gem (GG III.8, pp. 137–159) gives closed forms, in Euler's beta function, for the volume and
the body-frame inertia tensor of constant-density superquadric ellipsoids and toroids, plus the
parametric surfaces, inside–outside functions and normals those solids are built from. This module
implements all of it as pure, batched, differentiable JAX functions.

Shape parameters (the gem's names, p. 137):

* ``a`` — principal radii ``(a1, a2, a3)`` along x, y, z, shape ``(..., 3)`` (radii, not diameters);
* ``e`` — east–west exponent (the cross-section in the xy-plane is the superellipse of exponent e);
* ``n`` — north–south exponent (the profile in any vertical plane through the z-axis);
* ``alpha`` — the toroid's hole parameter: the centre line of the tube is the superellipse scaled by
  ``alpha`` and the tube's half-thickness is 1 in the same units, so ``alpha >= 1`` keeps the hole open.

``e = n = 1`` is an ellipsoid (or a torus), ``e, n -> 0`` a box (or a rectangular toroid), ``e = 2`` a
diamond cross-section, ``e, n > 2`` pinched shapes. Batch dimensions of ``a[..., 0]``, ``e``, ``n``
(and ``alpha``, ``u``, ``v``, points) broadcast together.

**Limits.** The gem's formulas contain products such as ``e * beta(e/2, e/2)``, which are ``0 * inf``
at ``e = 0``. They are evaluated here as :func:`xbeta`, ``x B(p x, q x) = (p+q)/(p q) · Γ(1+px)
Γ(1+qx) / Γ(1+(p+q)x)`` through ``gammaln``, an analytic function of ``x`` on ``x > -1/max(p, q)``,
so the block (``e = n = 0``), cylinder (``n = 0``) and pillow (``e = 0``) limits are exact values of
the same formula, with correct gradients there.

**Errors.** Shapes are always checked; values (``a > 0``, exponents ``>= 0``, ``alpha >= 1``,
``density > 0``) raise a ``ValueError`` when the arguments are concrete. Under ``jit`` the values cannot
be inspected: the mass properties (volumes, second moments, inertia tensors) are then **NaN** wherever a
parameter is invalid, never the analytic continuation of the closed forms (which at ``e = -0.1`` would
be a plausible-looking 5.31). The geometry functions (surfaces, inside–outside functions, normals) are
not guarded under ``jit``: invalid parameters give meaningless points or NaN there. :func:`xbeta` is the
plain analytic function on ``x > -1/max(p, q)``.

References: Barr (1981), IEEE CG&A 1(1) 11–23; Barr (1992), GG III.8; Jaklič, Leonardis & Solina
(2000), *Segmentation and Recovery of Superquadrics*, ch. 2.
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
from jax.scipy.special import gammaln

from gems._validate import as_float, check_trailing_shape, check_values, is_concrete
from gems.safe_math import safe_norm, signed_pow
from gems.transform.quaternion import normalize as _q_normalize

__all__ = [
    "xbeta",
    "ellipsoid_volume",
    "toroid_volume",
    "ellipsoid_second_moments",
    "toroid_second_moments",
    "inertia_from_second_moments",
    "ellipsoid_inertia",
    "toroid_inertia",
    "inertia_world",
    "ellipsoid_surface",
    "toroid_surface",
    "parametric_normal",
    "ellipsoid_inside_outside",
    "toroid_inside_outside",
    "ellipsoid_implicit_normal",
    "toroid_implicit_normal",
    "ellipsoid_gauge",
    "ellipsoid_radius",
    "ellipsoid_mesh",
    "toroid_mesh",
    "gamma_barr",
    "rotation_matrix_as_printed",
]


# --------------------------------------------------------------------------------------------------
# argument checks
# --------------------------------------------------------------------------------------------------


def _radii(a):
    a = as_float(a, "a")
    check_trailing_shape(a, (3,), "a")
    check_values(lambda x: x > 0, a, f"a (principal radii) must be > 0, got {_show(a)}")
    return a


def _exponent(x, name: str, strict: bool = False):
    x = as_float(x, name)
    if strict:
        check_values(lambda t: t > 0, x, f"{name} (exponent) must be > 0 here, got {_show(x)}")
    else:
        check_values(lambda t: t >= 0, x, f"{name} (exponent) must be >= 0 (0 is the limiting shape), got {_show(x)}")
    return x


def _alpha(alpha, strict: bool):
    alpha = as_float(alpha, "alpha")
    if strict:
        check_values(lambda t: t > 1, alpha, f"alpha (toroid hole parameter) must be > 1, got {_show(alpha)}")
    else:
        check_values(lambda t: t >= 1, alpha, f"alpha (toroid hole parameter) must be >= 1, got {_show(alpha)}")
    return alpha


def _density(density):
    density = as_float(density, "density")
    check_values(lambda t: t > 0, density, f"density must be > 0, got {_show(density)}")
    return density


def _valid(value, *oks):
    """``value`` where every condition in ``oks`` holds, NaN elsewhere (batch axes of ``value`` lead).

    The eager checks above raise; under ``jit`` they cannot see the values, and the closed forms would
    quietly return their analytic continuation (``ellipsoid_volume`` at ``e = -0.1`` gives 5.31). This
    turns every invalid parameter into NaN instead. The NaN branch is a constant, so gradients at valid
    points (the limits ``e = 0``, ``n = 0``, ``alpha = 1`` included) are untouched.
    """
    ok = oks[0]
    for o in oks[1:]:
        ok = jnp.logical_and(ok, o)
    ok = jnp.reshape(ok, jnp.shape(ok) + (1,) * (jnp.ndim(value) - jnp.ndim(ok)))
    return jnp.where(ok, value, jnp.nan)


def _radii_ok(a):
    return jnp.all(a > 0, axis=-1)


def _show(x) -> str:
    if not is_concrete(x):
        return "a traced value"
    arr = np.asarray(x)
    return repr(arr.item()) if arr.size == 1 else f"an array with min {np.nanmin(arr)!r}"


# --------------------------------------------------------------------------------------------------
# beta-function products, stable at the limits
# --------------------------------------------------------------------------------------------------


def xbeta(x, p: float, q: float):
    """``x · B(p x, q x)``, finite and smooth at ``x = 0``.

    Parameters
    ----------
    x : array_like, shape (...)
        Exponent (``e`` or ``n``), ``x >= 0``; 0 is allowed and gives the limit ``(p + q) / (p q)``.
    p, q : float
        Positive constants (the gem uses ½, 1, 3/2, 2).

    Returns
    -------
    jax.Array, shape (...)

    Notes
    -----
    With ``Γ(z) = Γ(1 + z) / z``, ``B(px, qx) = Γ(px)Γ(qx)/Γ((p+q)x) = (p+q)/(p q x) · Γ(1+px)
    Γ(1+qx)/Γ(1+(p+q)x)``, so ``x B(px, qx) = (p+q)/(pq) · exp(lnΓ(1+px) + lnΓ(1+qx) − lnΓ(1+(p+q)x))``.
    This is analytic for ``x > -1/max(p, q)``; its derivative at 0 is
    ``(p+q)/(pq) · (p + q − (p + q)) ψ(1) = 0``.
    """
    return _xbeta(as_float(x, "x"), float(p), float(q))


# Every public function checks its arguments eagerly and then calls a jitted kernel: one compilation per
# argument signature instead of one per primitive when it is called eagerly (as the notebooks and tests do).
@functools.partial(jax.jit, static_argnums=(1, 2))
def _xbeta(x, p: float, q: float):
    c = (p + q) / (p * q)
    return c * jnp.exp(gammaln(1 + p * x) + gammaln(1 + q * x) - gammaln(1 + (p + q) * x))


# --------------------------------------------------------------------------------------------------
# volume, second moments, inertia
# --------------------------------------------------------------------------------------------------


def _split(a):
    return a[..., 0], a[..., 1], a[..., 2]


def ellipsoid_volume(a, e, n):
    """Volume of the superquadric ellipsoid, ``V_E = (2/3) a1 a2 a3 e n B(e/2, e/2) B(n, n/2)``.

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Principal radii, > 0 (length units).
    e, n : array_like, shape (...)
        East–west and north–south exponents, >= 0 (0 gives the limiting block/cylinder/pillow).

    Returns
    -------
    jax.Array, shape (...)
        Volume (length³). Differentiable in ``a``, ``e`` and ``n``, including at ``e = 0``, ``n = 0``.
        Under ``jit`` (no value checks) NaN wherever a parameter is invalid.

    Notes
    -----
    GG III.8, p. 141. ``e = n = 1`` gives ``4π a1 a2 a3 / 3``; ``e = n = 0`` gives ``8 a1 a2 a3``.

    Examples
    --------
    >>> float(ellipsoid_volume([1.0, 1.0, 1.0], 1.0, 1.0))  # doctest: +ELLIPSIS
    4.18879...
    """
    a = _radii(a)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _ellipsoid_volume(a, e, n)


@jax.jit
def _ellipsoid_volume(a, e, n):
    a1, a2, a3 = _split(a)
    V = (2.0 / 3.0) * a1 * a2 * a3 * _xbeta(e, 0.5, 0.5) * _xbeta(n, 1.0, 0.5)
    return _valid(V, _radii_ok(a), e >= 0, n >= 0)


def toroid_volume(a, alpha, e, n):
    """Volume of the superquadric toroid, ``V_T = 2 a1 a2 a3 α e n B(e/2, e/2) B(n/2, n/2)``.

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Radii, > 0: the tube's half-thickness is ``a1, a2`` in x, y and ``a3`` in z; the centre line
        is at ``alpha · (a1, a2)``.
    alpha : array_like, shape (...)
        Hole parameter, ``>= 1`` (``alpha = 1`` is the horn toroid whose hole closes to a point;
        below 1 the gem's shell parameterisation overlaps itself and the formula no longer gives the
        volume of a solid).
    e, n : array_like, shape (...)
        Exponents, >= 0.

    Returns
    -------
    jax.Array, shape (...)
        Volume (length³). ``e = n = 1``: the torus ``2π² α a1 a2 a3``.
        Under ``jit`` (no value checks) NaN wherever a parameter is invalid.

    Notes
    -----
    GG III.8, p. 141. The volume is linear in α (Pappus: cross-section area times the length of the
    centre line, here in the scaled sense).
    """
    a = _radii(a)
    alpha = _alpha(alpha, strict=False)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _toroid_volume(a, alpha, e, n)


@jax.jit
def _toroid_volume(a, alpha, e, n):
    a1, a2, a3 = _split(a)
    V = 2.0 * a1 * a2 * a3 * alpha * _xbeta(e, 0.5, 0.5) * _xbeta(n, 0.5, 0.5)
    return _valid(V, _radii_ok(a), alpha >= 1, e >= 0, n >= 0)


def ellipsoid_second_moments(a, e, n):
    """Geometric second moments ``(∫x², ∫y², ∫z²) dV`` of the superquadric ellipsoid (no density).

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Principal radii, > 0.
    e, n : array_like, shape (...)
        Exponents, >= 0.

    Returns
    -------
    jax.Array, shape (..., 3)
        ``(i1, i2, i3)`` in length⁵, about the centre (which is the centre of mass):

        * ``i1 = (2/5) a1³ a2 a3 e n B(3e/2, e/2) B(2n, n/2)``,
        * ``i2 = (2/5) a1 a2³ a3 e n B(e/2, 3e/2) B(2n, n/2)``,
        * ``i3 = (2/5) a1 a2 a3³ e n B(e/2, e/2) B(n, 3n/2)``.

        Under ``jit`` (no value checks) NaN wherever a parameter is invalid.

    Notes
    -----
    GG III.8, p. 141 and Appendix D (p. 154). The gem's Appendix D writes the i's with the density
    inside, its main text with the density outside; here they are purely geometric.
    """
    a = _radii(a)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _ellipsoid_second_moments(a, e, n)


@jax.jit
def _ellipsoid_second_moments(a, e, n):
    a1, a2, a3 = _split(a)
    v = 0.4 * a1 * a2 * a3
    bn = _xbeta(n, 2.0, 0.5)
    i1 = v * a1**2 * _xbeta(e, 1.5, 0.5) * bn
    i2 = v * a2**2 * _xbeta(e, 0.5, 1.5) * bn
    i3 = v * a3**2 * _xbeta(e, 0.5, 0.5) * _xbeta(n, 1.0, 1.5)
    return _valid(jnp.stack(jnp.broadcast_arrays(i1, i2, i3), axis=-1), _radii_ok(a), e >= 0, n >= 0)


def toroid_second_moments(a, alpha, e, n):
    """Geometric second moments ``(∫x², ∫y², ∫z²) dV`` of the superquadric toroid (no density).

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Radii, > 0.
    alpha : array_like, shape (...)
        Hole parameter, >= 1.
    e, n : array_like, shape (...)
        Exponents, >= 0.

    Returns
    -------
    jax.Array, shape (..., 3)
        ``(i1, i2, i3)`` in length⁵:

        * ``i1 = a1³ a2 a3 α e n B(3e/2, e/2) (2α² B(n/2, n/2) + 3 B(3n/2, n/2))``,
        * ``i2`` the same with ``a1 ↔ a2`` and ``B(e/2, 3e/2)``,
        * ``i3 = a1 a2 a3³ α e n B(e/2, e/2) B(n/2, 3n/2)``.

        Under ``jit`` (no value checks) NaN wherever a parameter is invalid.

    Notes
    -----
    GG III.8, p. 142 and Appendix D (pp. 156–159).
    """
    a = _radii(a)
    alpha = _alpha(alpha, strict=False)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _toroid_second_moments(a, alpha, e, n)


@jax.jit
def _toroid_second_moments(a, alpha, e, n):
    a1, a2, a3 = _split(a)
    v = a1 * a2 * a3 * alpha
    radial = 2.0 * alpha**2 * _xbeta(n, 0.5, 0.5) + 3.0 * _xbeta(n, 1.5, 0.5)
    i1 = v * a1**2 * _xbeta(e, 1.5, 0.5) * radial
    i2 = v * a2**2 * _xbeta(e, 0.5, 1.5) * radial
    i3 = v * a3**2 * _xbeta(e, 0.5, 0.5) * _xbeta(n, 0.5, 1.5)
    return _valid(jnp.stack(jnp.broadcast_arrays(i1, i2, i3), axis=-1), _radii_ok(a), alpha >= 1, e >= 0, n >= 0)


def inertia_from_second_moments(i, density=1.0):
    """Inertia tensor of a body whose products of inertia vanish: ``ρ diag(i2+i3, i1+i3, i1+i2)``.

    Parameters
    ----------
    i : array_like, shape (..., 3)
        Second moments ``(∫x², ∫y², ∫z²) dV`` about the centre of mass.
    density : array_like, shape (...)
        Mass per unit volume, > 0.

    Returns
    -------
    jax.Array, shape (..., 3, 3)
        Diagonal body-frame inertia tensor (mass × length²); under ``jit`` all NaN where ``density <= 0``
        or a moment is NaN.
    """
    i = as_float(i, "i")
    check_trailing_shape(i, (3,), "i")
    rho = _density(density)
    return _inertia_from_second_moments(i, rho)


@jax.jit
def _inertia_from_second_moments(i, rho):
    i1, i2, i3 = i[..., 0], i[..., 1], i[..., 2]
    diag = jnp.stack([i2 + i3, i1 + i3, i1 + i2], axis=-1) * jnp.asarray(rho)[..., None]
    # NaN moments (invalid shape parameters under jit) make the whole tensor NaN, not just its diagonal
    return _valid(diag[..., :, None] * jnp.eye(3, dtype=diag.dtype), rho > 0, ~jnp.any(jnp.isnan(i), axis=-1))


def ellipsoid_inertia(a, e, n, density=1.0):
    """Body-frame inertia tensor of a constant-density superquadric ellipsoid about its centre.

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Principal radii, > 0.
    e, n : array_like, shape (...)
        Exponents, >= 0.
    density : array_like, shape (...), default 1
        Mass per unit volume, > 0 (``density = 1`` gives the gem's tables, "I/ρ").

    Returns
    -------
    jax.Array, shape (..., 3, 3)
        ``I = ρ diag(i2 + i3, i1 + i3, i1 + i2)`` with ``i`` from :func:`ellipsoid_second_moments`.
        Off-diagonal entries are 0 (the body is symmetric under each reflection x→−x, y→−y, z→−z).

    Notes
    -----
    GG III.8, p. 141. For a sphere of radius r this is ``(2/5) M r² 1``.
    """
    return inertia_from_second_moments(ellipsoid_second_moments(a, e, n), density)


def toroid_inertia(a, alpha, e, n, density=1.0):
    """Body-frame inertia tensor of a constant-density superquadric toroid about its centre.

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Radii, > 0.
    alpha : array_like, shape (...)
        Hole parameter, >= 1.
    e, n : array_like, shape (...)
        Exponents, >= 0.
    density : array_like, shape (...), default 1
        Mass per unit volume, > 0.

    Returns
    -------
    jax.Array, shape (..., 3, 3)
        Diagonal body-frame inertia tensor; for the round torus (``a = (r, r, r)``, ``e = n = 1``)
        ``I33 = M (R² + 3r²/4)`` with ``R = α r``.

    Notes
    -----
    GG III.8, p. 142.
    """
    return inertia_from_second_moments(toroid_second_moments(a, alpha, e, n), density)


def __getattr__(name):
    # ``inertia_world`` (R I Rᵀ) lives with the rigid-body equations of motion; re-exported lazily so
    # that importing this module never imports the integrator (and no import cycle can form).
    if name == "inertia_world":
        from gems.transform.rigid_body import inertia_world

        return inertia_world
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# --------------------------------------------------------------------------------------------------
# surfaces and normals (Appendix A)
# --------------------------------------------------------------------------------------------------


def _c(w, m):
    return signed_pow(jnp.cos(w), m)


def _s(w, m):
    return signed_pow(jnp.sin(w), m)


def ellipsoid_surface(u, v, a, e, n):
    """Point ``x(u, v)`` of the superquadric ellipsoid's surface (GG III.8, Appendix A, p. 147).

    ``x = a1 c(v, n) c(u, e)``, ``y = a2 c(v, n) s(u, e)``, ``z = a3 s(v, n)`` with
    ``c(w, m) = sgn(cos w) |cos w|^m`` and ``s(w, m) = sgn(sin w) |sin w|^m`` (``sgn(0) = 0``).

    Parameters
    ----------
    u : array_like, shape (...)
        Longitude (radians), ``-π <= u < π``.
    v : array_like, shape (...)
        Latitude (radians), ``-π/2 <= v <= π/2``.
    a : array_like, shape (..., 3)
        Principal radii, > 0.
    e, n : array_like, shape (...)
        Exponents, > 0 (at exactly 0 every point would sit on an edge or corner).

    Returns
    -------
    jax.Array, shape (..., 3)
    """
    u, v = as_float(u, "u"), as_float(v, "v")
    a = _radii(a)
    e, n = _exponent(e, "e", strict=True), _exponent(n, "n", strict=True)
    return _ellipsoid_surface(u, v, a, e, n)


@jax.jit
def _ellipsoid_surface(u, v, a, e, n):
    cv = _c(v, n)
    pts = [a[..., 0] * cv * _c(u, e), a[..., 1] * cv * _s(u, e), a[..., 2] * _s(v, n)]
    return jnp.stack(jnp.broadcast_arrays(*pts), axis=-1)


def toroid_surface(u, v, a, alpha, e, n):
    """Point ``x(u, v)`` of the superquadric toroid's surface (GG III.8, Appendix A, p. 147).

    ``x = a1 (α + c(v, n)) c(u, e)``, ``y = a2 (α + c(v, n)) s(u, e)``, ``z = a3 s(v, n)``.

    Parameters
    ----------
    u, v : array_like, shape (...)
        Angles (radians), both in ``[-π, π)``: ``v`` goes all the way round the tube.
    a : array_like, shape (..., 3)
        Radii, > 0.
    alpha : array_like, shape (...)
        Hole parameter, > 1 (the gem's condition; ``alpha = 1`` would pinch the surface onto the axis).
    e, n : array_like, shape (...)
        Exponents, > 0.

    Returns
    -------
    jax.Array, shape (..., 3)
    """
    u, v = as_float(u, "u"), as_float(v, "v")
    a = _radii(a)
    alpha = _alpha(alpha, strict=True)
    e, n = _exponent(e, "e", strict=True), _exponent(n, "n", strict=True)
    return _toroid_surface(u, v, a, alpha, e, n)


@jax.jit
def _toroid_surface(u, v, a, alpha, e, n):
    ring = alpha + _c(v, n)
    pts = [a[..., 0] * ring * _c(u, e), a[..., 1] * ring * _s(u, e), a[..., 2] * _s(v, n)]
    return jnp.stack(jnp.broadcast_arrays(*pts), axis=-1)


def parametric_normal(u, v, a, e, n, unit: bool = False):
    """Outward normal at ``x(u, v)``, the gem's parametric form, for ellipsoids *and* toroids.

    ``N = (c(v, 2−n) c(u, 2−e) / a1, c(v, 2−n) s(u, 2−e) / a2, s(v, 2−n) / a3)`` (GG III.8, p. 148).
    The toroid's ``alpha`` does not enter: the normal of the tube at parameter ``v`` is that of the
    ellipsoid at the same ``(u, v)``.

    Parameters
    ----------
    u, v : array_like, shape (...)
        Surface parameters (radians), as in :func:`ellipsoid_surface` or :func:`toroid_surface`.
    a : array_like, shape (..., 3)
        Radii, > 0.
    e, n : array_like, shape (...)
        Exponents, > 0.
    unit : bool, default False
        Return ``N / |N|`` (the gem's vector is not unit length).

    Returns
    -------
    jax.Array, shape (..., 3)
        Parallel to ``∂x/∂u × ∂x/∂v`` and to ``∇f`` with the same (outward) orientation. For ``n > 2``
        or ``e > 2`` the exponent ``2 − n`` is negative: at the pinch points (``cos v = 0`` etc.)
        the true vector is unbounded and the zero-safe power returns 0 for that factor, so the
        pole's normal is ``(0, 0, ±1/a3)``.
    """
    u, v = as_float(u, "u"), as_float(v, "v")
    a = _radii(a)
    e, n = _exponent(e, "e", strict=True), _exponent(n, "n", strict=True)
    return _parametric_normal(u, v, a, e, n, bool(unit))


@functools.partial(jax.jit, static_argnums=5)
def _parametric_normal(u, v, a, e, n, unit: bool):
    cv = _c(v, 2.0 - n)
    comps = [cv * _c(u, 2.0 - e) / a[..., 0], cv * _s(u, 2.0 - e) / a[..., 1], _s(v, 2.0 - n) / a[..., 2]]
    nv = jnp.stack(jnp.broadcast_arrays(*comps), axis=-1)
    if unit:
        r = safe_norm(nv, keepdims=True)
        nv = nv / jnp.where(r == 0, 1.0, r)
    return nv


# --------------------------------------------------------------------------------------------------
# inside–outside functions (Appendix A), evaluated without overflow
# --------------------------------------------------------------------------------------------------


def _pow0(r, p):
    """``r**p`` for ``r >= 0`` with value 0 and gradient 0 at ``r = 0`` (needs ``p > 0``)."""
    zero = r == 0
    return jnp.where(zero, 0.0, jnp.where(zero, 1.0, r) ** p)


def _pnorm2(x, y, p):
    """``(x**p + y**p)**(1/p)`` for ``x, y >= 0`` and ``0 < p <= inf``, without overflow or underflow.

    Scaled by ``m = max(x, y)`` (as ``hypot`` is): the ratios lie in [0, 1] and their powers in
    [0, 1], so ``p = 2/e`` may be huge (``e -> 0``) and the result tends to ``max(x, y)``. The
    function is homogeneous of degree 1, so the gradient through ``m`` cancels (Euler's theorem).
    """
    m = jnp.maximum(x, y)
    zero = m == 0
    ms = jnp.where(zero, 1.0, m)
    s = _pow0(x / ms, p) + _pow0(y / ms, p)  # in [1, 2]
    return jnp.where(zero, 0.0, ms * s ** (1.0 / p))


def _points(p):
    p = as_float(p, "p")
    check_trailing_shape(p, (3,), "p")
    return p


def ellipsoid_gauge(p, a, e, n):
    """Gauge (Minkowski functional) of the superquadric ellipsoid: ``g(p) < 1`` inside, ``= 1`` on it.

    ``g(p) = ( (|x/a1|^{2/e} + |y/a2|^{2/e})^{e/n} + |z/a3|^{2/n} )^{n/2}``, homogeneous of degree 1
    (``g(t p) = t g(p)`` for ``t >= 0``), so the gem's inside–outside function is ``f = g^{2/n} − 1``
    and the surface point along the ray through ``p`` is ``p / g(p)``.

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Points in the body frame.
    a : array_like, shape (..., 3)
        Principal radii, > 0.
    e, n : array_like, shape (...)
        Exponents, >= 0. At exactly 0 the value is the limit (``max`` replaces the power sum); the
        gradient in ``e`` or ``n`` is not finite there.

    Returns
    -------
    jax.Array, shape (...)
        Dimensionless. Computed as nested scaled power means, so ``2/e`` and ``2/n`` may be huge
        (``e, n -> 0``) without overflow; float32-safe.
    """
    a = _radii(a)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _ellipsoid_gauge(_points(p), a, e, n)


@jax.jit
def _ellipsoid_gauge(p, a, e, n):
    q = jnp.abs(p / a)
    rxy = _pnorm2(q[..., 0], q[..., 1], 2.0 / e)
    return _pnorm2(rxy, q[..., 2], 2.0 / n)


def ellipsoid_inside_outside(p, a, e, n):
    """The gem's inside–outside function of the ellipsoid: ``f < 0`` inside, ``0`` on, ``> 0`` outside.

    ``f(x, y, z) = (|x/a1|^{2/e} + |y/a2|^{2/e})^{e/n} + |z/a3|^{2/n} − 1`` (GG III.8, p. 148).

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Points in the body frame.
    a : array_like, shape (..., 3)
        Principal radii, > 0.
    e, n : array_like, shape (...)
        Exponents, >= 0 (at 0 the limit: ``-1`` inside the block, ``inf`` outside).

    Returns
    -------
    jax.Array, shape (...)
        ``g(p)^{2/n} − 1`` with ``g`` from :func:`ellipsoid_gauge`; may be ``inf`` far outside for
        small ``n`` (the sign is still right).
    """
    a = _radii(a)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _ellipsoid_inside_outside(_points(p), a, e, n)


@jax.jit
def _ellipsoid_inside_outside(p, a, e, n):
    return _pow0(_ellipsoid_gauge(p, a, e, n), 2.0 / n) - 1.0


def toroid_inside_outside(p, a, alpha, e, n):
    """The gem's inside–outside function of the toroid: ``f < 0`` inside, ``0`` on, ``> 0`` outside.

    ``f = | (|x/a1|^{2/e} + |y/a2|^{2/e})^{e/2} − α |^{2/n} + |z/a3|^{2/n} − 1`` (GG III.8, p. 148).

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Points in the body frame.
    a : array_like, shape (..., 3)
        Radii, > 0.
    alpha : array_like, shape (...)
        Hole parameter, > 1.
    e, n : array_like, shape (...)
        Exponents, >= 0 (0: the limit, as for :func:`ellipsoid_inside_outside`).

    Returns
    -------
    jax.Array, shape (...)
    """
    a = _radii(a)
    alpha = _alpha(alpha, strict=True)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _toroid_inside_outside(_points(p), a, alpha, e, n)


@jax.jit
def _toroid_inside_outside(p, a, alpha, e, n):
    q = jnp.abs(p / a)
    rxy = _pnorm2(q[..., 0], q[..., 1], 2.0 / e)
    g = _pnorm2(jnp.abs(rxy - alpha), q[..., 2], 2.0 / n)
    return _pow0(g, 2.0 / n) - 1.0


@functools.partial(jax.jit, static_argnums=0)
def _grad_points(f, p, *args):
    out = jax.eval_shape(f, p, *args).shape
    pb = jnp.broadcast_to(p, out + (3,))
    # f is evaluated pointwise over the batch, so the gradient of the sum is the per-point gradient.
    return jax.grad(lambda q: jnp.sum(f(q, *args)))(pb)


def ellipsoid_implicit_normal(p, a, e, n):
    """``∇f`` of :func:`ellipsoid_inside_outside` at points ``p`` (the gem's implicit normal, p. 148).

    Parameters
    ----------
    p : array_like, shape (..., 3)
    a : array_like, shape (..., 3)
    e, n : array_like, shape (...), > 0

    Returns
    -------
    jax.Array, shape (..., 3)
        Unnormalised outward normal (for points on the surface), computed by ``jax.grad``.
    """
    a = _radii(a)
    e, n = _exponent(e, "e", strict=True), _exponent(n, "n", strict=True)
    return _grad_points(_ellipsoid_inside_outside, _points(p), a, e, n)


def toroid_implicit_normal(p, a, alpha, e, n):
    """``∇f`` of :func:`toroid_inside_outside` at points ``p`` (unnormalised, by ``jax.grad``).

    Parameters
    ----------
    p : array_like, shape (..., 3)
    a : array_like, shape (..., 3)
    alpha : array_like, shape (...), > 1
    e, n : array_like, shape (...), > 0

    Returns
    -------
    jax.Array, shape (..., 3)
    """
    a = _radii(a)
    alpha = _alpha(alpha, strict=True)
    e, n = _exponent(e, "e", strict=True), _exponent(n, "n", strict=True)
    return _grad_points(_toroid_inside_outside, _points(p), a, alpha, e, n)


def ellipsoid_radius(direction, a, e, n):
    """Distance from the centre to the ellipsoid's surface along ``direction``: ``|d| / g(d)``.

    Exact for every direction because the gauge :func:`ellipsoid_gauge` is homogeneous of degree 1
    (equivalently ``|d| F(d)^{-n/2}`` with ``F = f + 1``). This is the noise-free "range" a laser
    scanner at the centre would measure, the exact likelihood model for fitting from radial data.

    Parameters
    ----------
    direction : array_like, shape (..., 3)
        Nonzero directions (need not be unit).
    a : array_like, shape (..., 3)
        Principal radii, > 0.
    e, n : array_like, shape (...)
        Exponents, >= 0.

    Returns
    -------
    jax.Array, shape (...)
        Length units. Zero direction gives NaN.
    """
    d = as_float(direction, "direction")
    check_trailing_shape(d, (3,), "direction")
    a = _radii(a)
    e, n = _exponent(e, "e"), _exponent(n, "n")
    return _ellipsoid_radius(d, a, e, n)


@jax.jit
def _ellipsoid_radius(d, a, e, n):
    return jnp.linalg.norm(d, axis=-1) / _ellipsoid_gauge(d, a, e, n)


# --------------------------------------------------------------------------------------------------
# closed triangle meshes (for pyvista and for mesh-based checks)
# --------------------------------------------------------------------------------------------------


def _grid_faces(nu: int, rows: int, wrap_v: bool) -> np.ndarray:
    """Two triangles per quad of a ``rows × nu`` vertex grid, periodic in u (and in v if ``wrap_v``)."""
    j = np.arange(rows if wrap_v else rows - 1)[:, None]
    k = np.arange(nu)[None, :]
    a = j * nu + k
    b = j * nu + (k + 1) % nu
    c = ((j + 1) % rows) * nu + (k + 1) % nu
    d = ((j + 1) % rows) * nu + k
    t1 = np.stack([a, b, c], -1).reshape(-1, 3)
    t2 = np.stack([a, c, d], -1).reshape(-1, 3)
    return np.concatenate([t1, t2])


def _resolution(resolution):
    nu, nv = (int(r) for r in resolution)
    if nu < 3 or nv < 2:
        raise ValueError(f"resolution must be (nu >= 3, nv >= 2), got {tuple(resolution)}")
    return nu, nv


def ellipsoid_mesh(a, e, n, resolution=(64, 32)):
    """Closed, outward-oriented triangle mesh of the superquadric ellipsoid, on Barr's (u, v) grid.

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Principal radii, > 0.
    e, n : array_like, shape (...)
        Exponents, > 0.
    resolution : (int, int), default (64, 32)
        ``nu`` samples of ``u`` around the z-axis and ``nv`` latitude steps from pole to pole. Use
        multiples of 4 (and an even ``nv``) so the vertices include the points on the axes.

    Returns
    -------
    points : jax.Array, shape (..., 2 + (nv − 1) nu, 3)
        Vertices: the south pole, ``nv − 1`` rings of ``nu`` vertices, the north pole (batched over
        the leading dimensions of the shape parameters, and differentiable in them).
    faces : numpy.ndarray, shape (2 nu (nv − 1), 3), int
        Vertex indices, counter-clockwise seen from outside (normals ``(b − a) × (c − a)`` point
        out), so the mesh is a closed 2-manifold suitable for the divergence theorem. For pyvista:
        ``pv.PolyData.from_regular_faces(np.asarray(points), faces)``.
    """
    nu, nv = _resolution(resolution)
    a = _radii(a)
    e, n = _exponent(e, "e", strict=True), _exponent(n, "n", strict=True)
    points = _ellipsoid_mesh_points(a, e, n, nu, nv)
    # ring vertices are 1 + j*nu + k; poles are 0 and 1 + (nv-1)*nu
    body = _grid_faces(nu, nv - 1, wrap_v=False) + 1
    k = np.arange(nu)
    top = 1 + (nv - 1) * nu
    last = 1 + (nv - 2) * nu
    cap_s = np.stack([np.zeros(nu, int), 1 + (k + 1) % nu, 1 + k], -1)
    cap_n = np.stack([last + k, last + (k + 1) % nu, np.full(nu, top)], -1)
    faces = np.concatenate([cap_s, body, cap_n]).astype(np.int64)
    return points, faces


@functools.partial(jax.jit, static_argnums=(3, 4))
def _ellipsoid_mesh_points(a, e, n, nu: int, nv: int):
    dt = jnp.result_type(a, e, n)
    u = -jnp.pi + 2 * jnp.pi * jnp.arange(nu, dtype=dt) / nu
    v = -jnp.pi / 2 + jnp.pi * jnp.arange(1, nv, dtype=dt) / nv
    uu, vv = jnp.meshgrid(u, v)  # (nv-1, nu)
    batch = jnp.broadcast_shapes(a.shape[:-1], jnp.shape(e), jnp.shape(n))
    ex = lambda x: jnp.asarray(x)[..., None]  # noqa: E731 — broadcast a batch value against the vertices
    ring = _ellipsoid_surface(uu.ravel(), vv.ravel(), a[..., None, :], ex(e), ex(n))
    z = a[..., 2:3] * jnp.ones(batch + (1,), dt)
    zeros = jnp.zeros(batch + (1, 2), dt)
    south = jnp.concatenate([zeros, -z[..., None]], -1)
    north = jnp.concatenate([zeros, z[..., None]], -1)
    ring = jnp.broadcast_to(ring, batch + ring.shape[-2:])
    return jnp.concatenate([south, ring, north], axis=-2)


def toroid_mesh(a, alpha, e, n, resolution=(64, 32)):
    """Closed, outward-oriented triangle mesh of the superquadric toroid (a torus-topology grid).

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Radii, > 0.
    alpha : array_like, shape (...)
        Hole parameter, > 1.
    e, n : array_like, shape (...)
        Exponents, > 0.
    resolution : (int, int), default (64, 32)
        ``nu`` samples around the z-axis, ``nv`` around the tube (multiples of 4 recommended).

    Returns
    -------
    points : jax.Array, shape (..., nu nv, 3)
    faces : numpy.ndarray, shape (2 nu nv, 3), int
        Counter-clockwise seen from outside; a closed genus-1 2-manifold.
    """
    nu, nv = _resolution(resolution)
    a = _radii(a)
    alpha = _alpha(alpha, strict=True)
    e, n = _exponent(e, "e", strict=True), _exponent(n, "n", strict=True)
    return _toroid_mesh_points(a, alpha, e, n, nu, nv), _grid_faces(nu, nv, wrap_v=True).astype(np.int64)


@functools.partial(jax.jit, static_argnums=(4, 5))
def _toroid_mesh_points(a, alpha, e, n, nu: int, nv: int):
    dt = jnp.result_type(a, alpha, e, n)
    u = -jnp.pi + 2 * jnp.pi * jnp.arange(nu, dtype=dt) / nu
    v = -jnp.pi + 2 * jnp.pi * jnp.arange(nv, dtype=dt) / nv
    uu, vv = jnp.meshgrid(u, v)  # (nv, nu)
    ex = lambda x: jnp.asarray(x)[..., None]  # noqa: E731
    points = _toroid_surface(uu.ravel(), vv.ravel(), a[..., None, :], ex(alpha), ex(e), ex(n))
    batch = jnp.broadcast_shapes(a.shape[:-1], jnp.shape(alpha), jnp.shape(e), jnp.shape(n))
    return jnp.broadcast_to(points, batch + points.shape[-2:])


# --------------------------------------------------------------------------------------------------
# the gem's own numerics, kept for comparison (Appendices B and C)
# --------------------------------------------------------------------------------------------------

# Appendix C (p. 152): continued-fraction coefficients of Stirling's series for ln Γ.
_GAMMA_CF = (
    1 / 12,
    1 / 30,
    53 / 210,
    195 / 371,
    22999 / 22737,
    29944523 / 19733142,
    109535241009 / 48264275462,
)


def gamma_barr(x):
    """Γ(x) by the gem's Appendix C recipe: a continued fraction for ln Γ at ``x + 5``, shifted down.

    ``G(y) = ½ ln 2π − y + (y − ½) ln y + γ0/(y + γ1/(y + … + γ6/y))`` and
    ``Γ(x) = exp(G(x + 5)) / (x (x+1) (x+2) (x+3) (x+4))``.

    Parameters
    ----------
    x : array_like, shape (...)
        Positive reals.

    Returns
    -------
    jax.Array, shape (...)

    Notes
    -----
    GG III.8, p. 152 (the coefficients are those of Abramowitz & Stegun 6.1.48; the gem spells it
    "Abremowitz"). In float64 the relative error is below 1e-13 on (0, 10]; without the ``+5``
    shift it would be about 7e-4 at ``x = 1/2``. Kept to compare with ``jax.scipy.special.gamma``;
    the module itself uses ``gammaln``.
    """
    x = as_float(x, "x")
    check_values(lambda t: t > 0, x, f"gamma_barr needs x > 0, got {_show(x)}")
    return _gamma_barr(x)


@jax.jit
def _gamma_barr(x):
    y = x + 5.0
    t = _GAMMA_CF[6] / y
    for g in reversed(_GAMMA_CF[:6]):
        t = g / (y + t)
    log_g = 0.5 * math.log(2 * math.pi) - y + (y - 0.5) * jnp.log(y) + t
    return jnp.exp(log_g) / (x * (x + 1) * (x + 2) * (x + 3) * (x + 4))


def rotation_matrix_as_printed(q):
    """The rotation matrix of Appendix B (p. 150) exactly as printed, **with its two wrong entries**.

    Kept only to demonstrate the erratum: the printed ``R13 = 2 q1 q3 + 2 q2 q3`` and
    ``R31 = 2 q1 q3 − 2 q0 q1`` should be ``2 q1 q3 + 2 q0 q2`` and ``2 q1 q3 − 2 q0 q2``; with those two
    corrections it is :func:`gems.transform.quaternion.to_matrix`. The printed matrix is not
    orthogonal (``RᵀR ≠ 1``) unless ``q0 q2 = q2 q3`` and ``q0 q2 = q0 q1`` happen to hold.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions ``(q0, q1, q2, q3)``, scalar first; normalised here (the gem's ``q̂``).

    Returns
    -------
    jax.Array, shape (..., 3, 3)
    """
    q = as_float(q, "q")
    check_trailing_shape(q, (4,), "q")
    return _rotation_matrix_as_printed(q)


@jax.jit
def _rotation_matrix_as_printed(q):
    q0, q1, q2, q3 = jnp.moveaxis(_q_normalize(q), -1, 0)
    rows = [
        [1 - 2 * q2**2 - 2 * q3**2, 2 * q1 * q2 - 2 * q0 * q3, 2 * q1 * q3 + 2 * q2 * q3],
        [2 * q1 * q2 + 2 * q0 * q3, 1 - 2 * q1**2 - 2 * q3**2, 2 * q2 * q3 - 2 * q0 * q1],
        [2 * q1 * q3 - 2 * q0 * q1, 2 * q2 * q3 + 2 * q0 * q1, 1 - 2 * q1**2 - 2 * q2**2],
    ]
    return jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)
