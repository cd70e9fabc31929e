"""The rolling ball: mouse motion to rotation, its holonomy, and its SU(2), O(4) and Lorentz relatives.

Andrew J. Hanson, *The Rolling Ball*, Graphics Gems III, II.3, pp. 51–60.

A mouse increment ``(dx, dy)`` (screen units, ``y`` up, ``z`` towards the viewer) turns the object about
the axis ``n = (-dy, dx, 0)/dr`` that lies in the screen plane perpendicular to the motion, by the angle
``θ = arctan(dr/R)`` (the gem's choice, Eq. 2) or ``θ = dr/R`` (a ball of radius ``R`` rolling without
slipping); ``dr = |(dx, dy)|``. Composing the increments of a closed mouse loop leaves a net turn about the
view axis of about ``-area/R²`` (counter-clockwise loop, clockwise turn): the holonomy of the rolling ball.

Conventions: column vectors (``p_new = M @ p``), radians, quaternions scalar-first ``(w, x, y, z)``,
batch dimensions lead. Everything is jit-able, vmap-able and differentiable; the formulas are written in
terms of ``s = dx² + dy²`` so that ``dr = 0`` needs no division (value *and* gradients finite there).
Lorentz boosts act on ``(x, y, t)`` and preserve ``diag(1, 1, -1)``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from gems import _validate
from gems.safe_math import safe_div, safe_norm
from gems.transform import quaternion as quat

__all__ = [
    "screen_axis",
    "roll_angle",
    "rolling_matrix",
    "rolling_quaternion",
    "su2",
    "roll_path",
    "roll_path_history",
    "roll_path_quaternion",
    "strokes_path",
    "rotation_vector",
    "holonomy_angle",
    "rotation_generators",
    "o4_generators",
    "o4_rolling_matrix",
    "boost_generators",
    "boost",
    "boost_path",
    "lorentz_decompose",
    "ETA",
]

LAWS = ("atan", "linear")
SCREENS = ("y-up", "y-down")
FRAMES = ("space", "body")


# ----------------------------------------------------------------------------------------------- helpers
def _d(dxdy, name="dxdy"):
    d = _validate.as_float(dxdy, name)
    _validate.check_trailing_shape(d, (2,), name)
    return d


def _radius(R, dtype, name="R"):
    R = jnp.asarray(R, dtype)
    _validate.check_values(lambda r: r > 0, R, f"{name} must be positive, got {R}")
    return R


def _choice(value, options, name):
    if value not in options:
        raise ValueError(f"{name} must be one of {options}, got {value!r}")


def _perp(d, screen):
    """``u = dr · n``: the unnormalised axis ``(-dy, dx, 0)`` (y up) or ``(dy, dx, 0)`` (y down, as in 3d.c)."""
    _choice(screen, SCREENS, "screen")
    dx, dy = d[..., 0], d[..., 1]
    ux = -dy if screen == "y-up" else dy
    return jnp.stack([ux, dx, jnp.zeros_like(dx)], axis=-1)


def _scaled(d, R):
    """``(d/c, R/c)`` with ``c`` a power of two in ``(m, 2m]``, ``m = max(|dx|, |dy|, R)`` (clipped to the range).

    Every rolling-ball rotation depends on ``d/R`` only (the axis on the direction, the angle on ``dr/R``), so
    dividing both by ``c`` changes nothing (exactly: ``c`` is a power of two) and ``dx² + dy²`` cannot
    overflow, however large the increment (``θ → π/2`` for the gem's law). ``c`` is held constant for
    differentiation, which is exact because the result is homogeneous of degree 0 in ``(d, R)``.
    """
    m = lax.stop_gradient(jnp.maximum(jnp.max(jnp.abs(d), axis=-1), R))
    fi = jnp.finfo(d.dtype)
    _, e = jnp.frexp(m)
    e = jnp.clip(e, int(fi.minexp) + 2, int(fi.maxexp) - 2)  # 1/c stays normal (XLA flushes subnormals)
    inv = jnp.ldexp(jnp.ones_like(m), -e)
    return d * inv[..., None], R * inv


def _increment(dxdy, R, law, screen):
    """The increment scaled as in :func:`_scaled`, its axis direction ``u`` (unnormalised), ``s = |d|²`` and
    the law's coefficients ``(a, b, c, h)`` of :func:`_coefficients`."""
    d = _d(dxdy)
    R = _radius(R, d.dtype)
    d, R = _scaled(d, R)
    s = jnp.sum(d * d, axis=-1)
    return d, _perp(d, screen), s, _coefficients(s, R, law)


def _cut(dtype):
    # below this value of s the Taylor polynomials are exact to rounding (next term < eps · value)
    return jnp.finfo(dtype).eps ** 0.5


def _sinc_sqrt(s):
    """``sin(√s)/√s`` for ``s >= 0``, smooth at 0 (double where: no NaN in value or gradient)."""
    small = s < _cut(s.dtype)
    ss = jnp.where(small, 1.0, s)
    r = jnp.sqrt(ss)
    return jnp.where(small, 1.0 - s / 6.0 + s * s / 120.0, jnp.sin(r) / r)


def _cos_sqrt(s):
    """``cos(√s)`` for ``s >= 0``, smooth at 0 (double where)."""
    small = s < _cut(s.dtype)
    ss = jnp.where(small, 1.0, s)
    return jnp.where(small, 1.0 - s / 2.0 + s * s / 24.0, jnp.cos(jnp.sqrt(ss)))


def _coefficients(s, R, law):
    """``(sin θ/dr, (1 - cos θ)/dr², cos(θ/2), sin(θ/2)/dr)`` as smooth functions of ``s = dr²``."""
    _choice(law, LAWS, "law")
    if law == "atan":  # cos θ = R/ρ, sin θ = dr/ρ with ρ = √(R² + dr²): nothing divides by dr
        rho = jnp.sqrt(R * R + s)
        a = 1.0 / rho
        b = 1.0 / (rho * (rho + R))
        c = jnp.sqrt((rho + R) / (2.0 * rho))
        h = 1.0 / jnp.sqrt(2.0 * rho * (rho + R))
    else:  # θ = dr/R
        t2 = s / (R * R)
        a = _sinc_sqrt(t2) / R
        b = 0.5 * _sinc_sqrt(t2 / 4.0) ** 2 / (R * R)
        c = _cos_sqrt(t2 / 4.0)
        h = _sinc_sqrt(t2 / 4.0) / (2.0 * R)
    return a, b, c, h


# -------------------------------------------------------------------------------------------- one step
def screen_axis(dxdy, screen: str = "y-up") -> jax.Array:
    """Unit rotation axis of a mouse increment, Eq. (1): ``n = (-dy, dx, 0)/dr``.

    Parameters
    ----------
    dxdy : array_like, shape ``(..., 2)``
        Mouse increments in screen units.
    screen : {"y-up", "y-down"}
        ``"y-up"``: right-handed screen coordinates (the gem's Eq. 1). ``"y-down"``: window-system
        coordinates with ``y`` growing downwards, as the gem's ``3d.c`` assumes; the axis is then
        ``(dy, dx, 0)/dr``.

    Returns
    -------
    jax.Array, shape ``(..., 3)``
        Unit vectors in the screen plane, perpendicular to the motion; ``(0, 0, 0)`` where ``dr = 0``
        (no motion, no axis; the gradient stays finite there).
    """
    d = _d(dxdy)
    u = _perp(d, screen)
    return safe_div(u, safe_norm(d, keepdims=True))


def roll_angle(dxdy, R=100.0, law: str = "atan") -> jax.Array:
    """Rotation angle of a mouse increment: ``arctan(dr/R)`` (Eq. 2) or ``dr/R``; shape ``(...)``, radians."""
    d = _d(dxdy)
    R = _radius(R, d.dtype)
    _choice(law, LAWS, "law")
    r = safe_norm(d)
    return jnp.arctan2(r, R) if law == "atan" else r / R


def rolling_matrix(dxdy, R=100.0, law: str = "atan", screen: str = "y-up") -> jax.Array:
    """Rotation matrix of one mouse increment (Eqs. 1–3, corrected Eq. 4), ``(..., 2) -> (..., 3, 3)``.

    Parameters
    ----------
    dxdy : array_like, shape ``(..., 2)``
        Mouse increments ``(dx, dy)`` in pixels.
    R : float or array broadcasting against ``(...)``
        The ball's radius in pixels (the gem suggests about 100). Must be positive.
    law : {"atan", "linear"}
        ``"atan"``: the gem's ``θ = arctan(dr/R)``, so ``cos θ = R/√(R² + dr²)``, ``sin θ = dr/√(R² + dr²)``
        without a trigonometric call. ``"linear"``: ``θ = dr/R``, a ball rolling without slipping.
        The two agree to ``O(dr³/R³)``.
    screen : {"y-up", "y-down"}
        Orientation of the mouse's ``y`` (see :func:`screen_axis`).

    Returns
    -------
    jax.Array, shape ``(..., 3, 3)``
        ``M = I + sin θ [n]× + (1 - cos θ) [n]×²`` for column vectors (``p' = M @ p``); the identity for
        ``dr = 0``, with finite gradients of every order there.

    Notes
    -----
    With ``u = dr · n`` and ``s = dr²`` the matrix is ``I + a [u]× + b (u uᵀ - s I)`` with
    ``a = sin θ/dr`` and ``b = (1 - cos θ)/dr²``; for the gem's law ``a = 1/ρ`` and ``b = 1/(ρ(ρ + R))``
    with ``ρ = √(R² + s)``, smooth at ``s = 0``. ``dxdy`` and ``R`` are first divided by a common power of two
    (the rotation depends on their ratio only), so huge increments give the quarter turn, not an overflow.
    GG III, II.3, pp. 53–54. Under ``jit`` a non-positive
    ``R`` is not detected: ``R < 0`` gives the rotation by ``π - arctan(dr/|R|)`` (atan law), ``R = 0``
    gives NaN at ``dr = 0``.
    """
    d, u, s, (a, b, _, _) = _increment(dxdy, R, law, screen)
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    one = jnp.ones_like(s)
    rows = [
        [one + b * (ux * ux - s), b * ux * uy - a * uz, b * ux * uz + a * uy],
        [b * uy * ux + a * uz, one + b * (uy * uy - s), b * uy * uz - a * ux],
        [b * uz * ux - a * uy, b * uz * uy + a * ux, one + b * (uz * uz - s)],
    ]
    return jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)


def rolling_quaternion(dxdy, R=100.0, law: str = "atan", screen: str = "y-up") -> jax.Array:
    """Unit quaternion ``(cos θ/2, n sin θ/2)`` of one mouse increment (Eq. 8), ``(..., 2) -> (..., 4)``.

    For the gem's law this is ``normalize(R + ρ, -dy, dx, 0)`` with ``ρ = √(R² + dr²)``: the half-angle
    of ``arctan(dr/R)`` needs no trigonometry and no division by ``dr``. Parameters as for
    :func:`rolling_matrix`; ``quaternion.to_matrix`` of the result equals :func:`rolling_matrix`.
    """
    d, u, s, (_, _, c, h) = _increment(dxdy, R, law, screen)
    return jnp.concatenate([c[..., None], h[..., None] * u], axis=-1)


def su2(dxdy, R=100.0, law: str = "atan", screen: str = "y-up") -> jax.Array:
    """The SU(2) matrix ``U = I cos θ/2 - i (n·σ) sin θ/2`` of one increment (Eq. 8), ``(..., 2, 2)`` complex.

    ``U (v·σ) U† = (M v)·σ`` with ``M`` = :func:`rolling_matrix`; the quaternion ``(w, x, y, z)`` is
    ``U = w I - i (x σx + y σy + z σz)``.
    """
    q = rolling_quaternion(dxdy, R, law, screen)
    w, x, y, z = jnp.moveaxis(q, -1, 0)
    r0 = jnp.stack([w - 1j * z, -1j * x - y], axis=-1)
    r1 = jnp.stack([-1j * x + y, w + 1j * z], axis=-1)
    return jnp.stack([r0, r1], axis=-2)


# ------------------------------------------------------------------------------------------------ paths
def _increments(points, name="points"):
    p = _d(points, name)
    if p.ndim < 2 or p.shape[-2] < 2:
        raise ValueError(f"{name} must have shape (..., N + 1, 2) with N >= 1 increments, got {tuple(p.shape)}")
    return jnp.moveaxis(p[..., 1:, :] - p[..., :-1, :], -2, 0)  # (N, ..., 2)


def _scan_path(step_fn, init, incs, frame, history):
    _choice(frame, FRAMES, "frame")

    def body(m, d):
        k = step_fn(d)
        m = k @ m if frame == "space" else m @ k
        return m, (m if history else None)

    final, hist = lax.scan(body, init, incs)
    return final, hist


def roll_path(points, R=100.0, law: str = "atan", screen: str = "y-up", frame: str = "space") -> jax.Array:
    """Net rotation of a mouse path, composed increment by increment with ``lax.scan``.

    Parameters
    ----------
    points : array_like, shape ``(..., N + 1, 2)``
        Successive mouse positions (pixels); the increments are their differences.
    R, law, screen
        As for :func:`rolling_matrix`.
    frame : {"space", "body"}
        ``"space"`` (the gem's rolling ball): each increment turns the object about a *screen* axis,
        ``M ← M_k M``. ``"body"``: each increment turns about the object's own axes, ``M ← M M_k``.

    Returns
    -------
    jax.Array, shape ``(..., 3, 3)``
    """
    incs = _increments(points)
    R = _radius(R, incs.dtype)
    eye = jnp.broadcast_to(jnp.eye(3, dtype=incs.dtype), incs.shape[1:-1] + (3, 3))
    final, _ = _scan_path(lambda d: rolling_matrix(d, R, law, screen), eye, incs, frame, False)
    return final


def roll_path_history(points, R=100.0, law: str = "atan", screen: str = "y-up", frame: str = "space"):
    """All partial products of :func:`roll_path`, shape ``(..., N + 1, 3, 3)`` (the identity first)."""
    incs = _increments(points)
    R = _radius(R, incs.dtype)
    eye = jnp.broadcast_to(jnp.eye(3, dtype=incs.dtype), incs.shape[1:-1] + (3, 3))
    _, hist = _scan_path(lambda d: rolling_matrix(d, R, law, screen), eye, incs, frame, True)
    return jnp.moveaxis(jnp.concatenate([eye[None], hist], axis=0), 0, -3)


def roll_path_quaternion(points, R=100.0, law: str = "atan", screen: str = "y-up", frame: str = "space"):
    """:func:`roll_path` with quaternions (Eq. 8): ``q ← q_k ⊗ q`` (space) or ``q ⊗ q_k``; shape ``(..., 4)``.

    The product is renormalised at the end (the increments are unit to rounding).
    """
    incs = _increments(points)
    R = _radius(R, incs.dtype)
    _choice(frame, FRAMES, "frame")
    q0 = jnp.broadcast_to(quat.identity((), incs.dtype), incs.shape[1:-1] + (4,))

    def body(q, d):
        k = rolling_quaternion(d, R, law, screen)
        return (quat.multiply(k, q) if frame == "space" else quat.multiply(q, k)), None

    q, _ = lax.scan(body, q0, incs)
    return quat.normalize(q)


def strokes_path(strokes, substeps: int = 8, start=(0.0, 0.0)) -> jax.Array:
    """Mouse positions of straight strokes, each cut into ``substeps`` equal mouse events.

    Parameters
    ----------
    strokes : array_like, shape ``(..., K, 2)``
        Displacement of each stroke (pixels).
    substeps : int
        Mouse events per stroke (static).
    start : array_like, shape ``(2,)``
        The first position (the rolling ball ignores it: only differences count).

    Returns
    -------
    jax.Array, shape ``(..., K * substeps + 1, 2)``, ready for :func:`roll_path`; differentiable in
    ``strokes``.
    """
    st = _d(strokes, "strokes")
    if st.ndim < 2:
        raise ValueError(f"strokes must have shape (..., K, 2), got {tuple(st.shape)}")
    if not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be a positive int, got {substeps!r}")
    inc = jnp.repeat(st / substeps, substeps, axis=-2)
    p0 = jnp.broadcast_to(jnp.asarray(start, st.dtype), st.shape[:-2] + (1, 2))
    return jnp.concatenate([p0, p0 + jnp.cumsum(inc, axis=-2)], axis=-2)


def rotation_vector(m) -> jax.Array:
    """Rotation vector ``θ n`` (angle in ``[0, π]``) of rotation matrices, ``(..., 3, 3) -> (..., 3)``."""
    m = _validate.as_float(m, "m")
    _validate.check_trailing_shape(m, (3, 3), "m")
    return 2.0 * quat.log(quat.from_matrix(m))[..., 1:]


def holonomy_angle(m) -> jax.Array:
    """The turn about the view axis ``z``: the ``z`` component of :func:`rotation_vector`; shape ``(...)``.

    Positive is counter-clockwise as seen by the viewer (right-hand rule about ``+z``).
    """
    return rotation_vector(m)[..., 2]


# ------------------------------------------------------------------------------------------- generators
def _np_generators():
    k = np.zeros((3, 3, 3))
    for i, (j, l) in enumerate([(1, 2), (2, 0), (0, 1)]):
        k[i, l, j], k[i, j, l] = 1.0, -1.0
    g = np.zeros((3, 3, 3))
    g[0, 0, 2] = g[0, 2, 0] = g[1, 1, 2] = g[1, 2, 1] = 1.0
    g[2, 1, 0], g[2, 0, 1] = 1.0, -1.0
    return k, g


_K3, _BOOST3 = _np_generators()  # host constants: no device work when a generator is asked for


def rotation_generators(dtype=None) -> jax.Array:
    """Right-handed matrix generators ``(K_x, K_y, K_z)``, shape ``(3, 3, 3)``: ``K_i v = e_i × v``.

    As matrices they satisfy ``[K_x, K_y] = +K_z``; the differential operators of the gem,
    ``L_x = y ∂z - z ∂y`` (the vector field ``K_x p``), satisfy ``[L_x, L_y] = -L_z`` (Eqs. 5–7).
    """
    return jnp.asarray(_K3, dtype=dtype or jnp.result_type(float))


def o4_generators(sign: int = +1, dtype=None) -> jax.Array:
    """The gem's printed 4×4 matrices ``(n·L±)`` for ``n = e_x, e_y, e_z`` (p. 58), shape ``(3, 4, 4)``.

    ``sign=+1`` gives ``L⁺``, ``-1`` gives ``L⁻``. They are twice the normalisation of Eq. (9); each squares
    to ``-I`` and the two families commute with each other.
    """
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    out = np.zeros((3, 4, 4))
    out[:, :3, :3] = _K3
    for i in range(3):
        out[i, i, 3], out[i, 3, i] = -sign, sign
    return jnp.asarray(out, dtype=dtype or jnp.result_type(float))


def o4_rolling_matrix(dxdy, R=100.0, sign: int = +1, law: str = "atan", screen: str = "y-up") -> jax.Array:
    """One of the two commuting O(4) rolling balls, Eq. (11): ``R± = I cos θ + (n·L±) sin θ``, ``(..., 4, 4)``.

    ``n`` and ``θ`` come from the mouse increment as in :func:`rolling_matrix`. ``R⁺(d)`` commutes with
    ``R⁻(d')`` for all increments; together they reach every rotation of 4-space.
    """
    d, u, s, (a, b, _, _) = _increment(dxdy, R, law, screen)
    G = o4_generators(sign, d.dtype)
    cos = 1.0 - b * s  # cos θ = 1 - (1 - cos θ)
    nL = jnp.einsum("...i,ijk->...jk", a[..., None] * u, G)  # sin θ (n·L±) = (sin θ/dr) (u·L±)
    return cos[..., None, None] * jnp.eye(4, dtype=d.dtype) + nL


# ------------------------------------------------------------------------------------------------ Lorentz
ETA = jnp.diag(jnp.array([1.0, 1.0, -1.0]))
"""The Minkowski form ``diag(1, 1, -1)`` on ``(x, y, t)`` preserved by O(2, 1)."""


def boost_generators(dtype=None) -> jax.Array:
    """Matrix generators ``(K_x, K_y, J)`` of O(2, 1) on ``(x, y, t)``, shape ``(3, 3, 3)``.

    ``K_x p`` is the vector field of the gem's ``B_x = t ∂x + x ∂t``, ``J p`` that of ``L = x ∂y - y ∂x``.
    As matrices ``[K_x, K_y] = -J``; as differential operators ``[B_x, B_y] = +L`` (p. 59).
    """
    return jnp.asarray(_BOOST3, dtype=dtype or jnp.result_type(float))


def boost(dxdy, s=100.0) -> jax.Array:
    """Lorentz boost of one mouse increment (Eqs. 12–13), ``(..., 2) -> (..., 3, 3)`` on ``(x, y, t)``.

    The velocity is ``v̂ tanh ξ = (dx, dy)/s`` (``ξ = artanh(dr/s)``). Written as
    ``[[I + γ²/((γ + 1) s²) d dᵀ, γ d/s], [γ dᵀ/s, γ]]`` with ``γ = cosh ξ = s/√(s² - dr²)``: smooth at
    ``dr = 0`` (the identity). Requires ``dr < s``: ``ValueError`` outside ``jit``; under ``jit``
    ``dr >= s`` gives inf or NaN.
    """
    d = _d(dxdy)
    s = jnp.asarray(s, d.dtype)
    _validate.check_values(lambda v: v > 0, s, f"s must be positive, got {s}")
    v = d / s[..., None] if s.ndim else d / s
    if _validate.is_concrete(d, s):  # on the host in float64: dr < s exactly, and no overflow of dx² for float32
        d64, s64 = np.asarray(d, np.float64), np.asarray(s, np.float64)
        _validate.check_values(
            lambda ok: ok, np.sum(d64 * d64, axis=-1) < s64 * s64,
            "a boost needs dr < s (speed below 1): some increment has dr >= s",
        )
    return _boost_unchecked(v)


def boost_path(points, s=100.0, frame: str = "space") -> jax.Array:
    """Composition of the boosts of a mouse path with ``lax.scan`` (``Λ ← B_k Λ`` for ``"space"``), ``(..., 3, 3)``."""
    incs = _increments(points)
    s = jnp.asarray(s, incs.dtype)
    if _validate.is_concrete(incs, s):
        boost(incs, s)  # validates every increment outside jit
    eye = jnp.broadcast_to(jnp.eye(3, dtype=incs.dtype), incs.shape[1:-1] + (3, 3))
    final, _ = _scan_path(lambda d: boost(d, s), eye, incs, frame, False)
    return final


def lorentz_decompose(lam):
    """Split ``Λ ∈ SO⁺(2, 1)`` as ``Λ = B(v) Rot(φ)``: returns ``(v (..., 2), φ (...))``.

    ``B(v)`` is the pure boost with velocity ``v`` (``|v| < 1``) and ``Rot(φ)`` the rotation by ``φ``
    (counter-clockwise, radians) of the spatial plane. ``v = Λ[:2, 2]/Λ[2, 2]`` because a rotation fixes
    the time axis. For a closed mouse loop ``φ`` is the Thomas (Wigner) rotation.
    """
    lam = _validate.as_float(lam, "lam")
    _validate.check_trailing_shape(lam, (3, 3), "lam")
    v = lam[..., :2, 2] / lam[..., 2:3, 2]
    rot = _boost_unchecked(-v) @ lam
    return v, jnp.arctan2(rot[..., 1, 0], rot[..., 0, 0])


def _boost_unchecked(v):
    """Pure boost with velocity ``v`` (``(..., 2)``, speed below 1; NaN or inf otherwise)."""
    q = jnp.sum(v * v, axis=-1)
    g = 1.0 / jnp.sqrt(1.0 - q)
    c = g * g / (g + 1.0)
    top = jnp.eye(2, dtype=v.dtype) + c[..., None, None] * v[..., :, None] * v[..., None, :]
    col = g[..., None] * v
    upper = jnp.concatenate([top, col[..., :, None]], axis=-1)
    lower = jnp.concatenate([col, g[..., None]], axis=-1)[..., None, :]
    return jnp.concatenate([upper, lower], axis=-2)
