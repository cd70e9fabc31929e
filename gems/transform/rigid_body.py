"""Rigid-body motion with a unit-quaternion attitude: Barr's Appendix B (GG III.8, pp. 152–153).

The state of a rigid body is Barr's four-tuple ``(x, q, P, L)``:

* ``x`` — the position of the centre of mass in the world frame, shape ``(..., 3)``;
* ``q`` — the unit quaternion ``(w, x, y, z)`` of the rotation that takes body coordinates to world
  coordinates (``p_world = x + R(q) p_body``), shape ``(..., 4)``;
* ``P`` — the linear momentum (world frame), shape ``(..., 3)``;
* ``L`` — the angular momentum about the centre of mass (world frame), shape ``(..., 3)``.

Momenta rather than velocities are the state because they are what forces and torques change directly
(``P' = F``, ``L' = T``); the velocities are derived from them, ``v = P / M`` and ``ω = I_world⁻¹ L``
with ``I_world = R I_body Rᵀ`` (GG III.8, p. 146). The attitude moves by ``q' = ½ (0, ω) ⊗ q``, which is
Barr's printed ``q' = ½ (−ω·r, sω + ω × r)`` for ``q = (s, r)``.

Two integrators are provided:

* :func:`rk4_step` — the classical fourth-order Runge–Kutta method on Barr's ODE, for any forces and torques.
  After every step ``q`` is renormalised (the exact flow keeps ``|q| = 1``; RK4 does not). Energy errors are
  O(h⁴) per unit time and drift secularly over long runs.
* :func:`splitting_step` — a Lie–Poisson splitting of the free rigid body into exact rotations about the three
  principal body axes (McLachlan 1993; Dullweber, Leimkuhler & McLachlan 1997; Hairer, Lubich & Wanner,
  *Geometric Numerical Integration*, §VII.5). Each sub-flow is solved in closed form, so the world angular
  momentum ``L`` is conserved *exactly* (bit for bit: the torque-free step never writes ``L``) and the energy
  error stays bounded, without drift, over arbitrarily long runs. Order 2 (Strang) or 4 (Yoshida triple jump).

:func:`simulate` runs either with :func:`jax.lax.scan`. Everything is jit-able, vmap-able, works in float32
and float64 and is differentiable in the state, the mass, the inertia tensor and the step size.

References: Barr (1992), GG III.8; Baraff (1997), *Rigid Body Simulation I*; Goldstein (1980), *Classical
Mechanics*, ch. 5; McLachlan (1993); Dullweber, Leimkuhler & McLachlan (1997).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_integer, check_trailing_shape, check_values, is_concrete
from gems.transform import quaternion as quat

__all__ = [
    "RigidBodyState",
    "initial_state",
    "inertia_world",
    "inertia_world_inv",
    "principal_frame",
    "angular_velocity",
    "body_angular_momentum",
    "kinetic_energy",
    "rotational_energy",
    "state_derivative",
    "euler_rhs",
    "rk4_step",
    "splitting_step",
    "simulate",
]


class RigidBodyState(NamedTuple):
    """Barr's rigid-body state ``(x, q, P, L)``; a NamedTuple, hence a JAX pytree.

    Attributes
    ----------
    x : array (..., 3)
        Centre of mass, world frame (length units).
    q : array (..., 4)
        Unit quaternion ``(w, x, y, z)``, body → world (``p_world = x + R(q) p_body``).
    P : array (..., 3)
        Linear momentum ``M v`` (mass × length / time).
    L : array (..., 3)
        Angular momentum about the centre of mass, world frame (mass × length² / time).

    A trajectory returned by :func:`simulate` has the same fields with a time axis inserted before the last
    one: ``x`` of shape ``(..., T, 3)`` and so on. Use ``jax.tree.map`` to slice or stack states.
    """

    x: jax.Array
    q: jax.Array
    P: jax.Array
    L: jax.Array


# ----------------------------------------------------------------------------------------------------------
# Input checks


def _vec3(v, name):
    v = as_float(v, name)
    check_trailing_shape(v, (3,), name)
    return v


def _state(state) -> RigidBodyState:
    if not isinstance(state, tuple) or len(state) != 4:
        raise ValueError(f"state must be a RigidBodyState (x, q, P, L), got {type(state).__name__}")
    x, q, P, L = state
    x, P, L = _vec3(x, "state.x"), _vec3(P, "state.P"), _vec3(L, "state.L")
    q = as_float(q, "state.q")
    check_trailing_shape(q, (4,), "state.q")
    return RigidBodyState(x, q, P, L)


def _mass(mass):
    mass = as_float(mass, "mass")
    check_values(lambda m: m > 0, mass, f"mass must be positive, got {np.asarray(mass) if is_concrete(mass) else mass}")
    return mass


def _inertia(inertia_body):
    I = as_float(inertia_body, "inertia_body")
    check_trailing_shape(I, (3, 3), "inertia_body")
    if is_concrete(I):
        a = np.asarray(I, dtype=np.float64)
        if np.all(np.isfinite(a)):
            scale = np.max(np.abs(a), axis=(-2, -1), keepdims=True)
            if not np.allclose(a, np.swapaxes(a, -1, -2), rtol=0, atol=1e-6 * float(np.max(scale, initial=0.0))):
                raise ValueError("inertia_body must be symmetric")
            if not np.all(np.linalg.eigvalsh(a) > 0):
                raise ValueError("inertia_body must be positive definite (all principal moments > 0)")
    return I


def _rotation(R):
    """``R`` as a float array of shape (..., 3, 3); eagerly, a ``ValueError`` unless every ``R`` is a rotation.

    A rotation has ``Rᵀ R = 1`` and ``det R = +1``. The tolerance on ``Rᵀ R`` is ``max(1e-6, 1000 eps)`` of
    the dtype (1.2e-4 in float32), so matrices built from float32 quaternions pass and a scaled, sheared or
    reflected matrix does not. Under ``jit`` nothing can be checked and ``R`` is used as given.
    """
    R = as_float(R, "R")
    check_trailing_shape(R, (3, 3), "R")
    if is_concrete(R):
        a = np.asarray(R, dtype=np.float64)
        tol = max(1e-6, 1000 * float(jnp.finfo(R.dtype).eps))
        with np.errstate(invalid="ignore"):
            dev = np.max(np.abs(np.swapaxes(a, -1, -2) @ a - np.eye(3)), axis=(-2, -1), initial=0.0)
            det = np.linalg.det(a)
        bad = ~(np.isfinite(dev) & (dev <= tol) & (det > 0))
        if np.any(bad):
            k = int(np.flatnonzero(bad.ravel())[0])
            raise ValueError(
                "R must be a rotation matrix (Rᵀ R = 1 within "
                f"{tol:.1e}, det R = +1), got max |Rᵀ R − 1| = {dev.ravel()[k]:.3g} and det R = {det.ravel()[k]:.3g}"
                + (f" (matrix {np.unravel_index(k, bad.shape)} of the batch)" if bad.ndim else "")
            )
    return R


def _diagonal_inertia(inertia_body):
    I = _inertia(inertia_body)
    if is_concrete(I):
        a = np.asarray(I, dtype=np.float64)
        off = a - np.einsum("...i,ij->...ij", np.diagonal(a, axis1=-2, axis2=-1), np.eye(3))
        scale = np.max(np.abs(a), axis=(-2, -1), keepdims=True)
        if np.any(np.abs(off) > 1e-6 * scale):
            raise ValueError(
                "splitting_step needs the body frame to be a principal frame (a diagonal inertia_body); "
                "rotate the body frame with principal_frame(inertia_body) first"
            )
    return jnp.diagonal(I, axis1=-2, axis2=-1)


def _rot(state: RigidBodyState) -> jax.Array:
    return quat.to_matrix(state.q)


def _matvec(M, v):
    return jnp.einsum("...ij,...j->...i", M, v)


def _inv3(I):
    """Inverse of a batch of 3×3 matrices by cofactors: elementwise arithmetic, cheap to compile and to
    differentiate (an LU solve inside every RK stage would dominate the compile time of a scan)."""
    a, b, c = I[..., 0, 0], I[..., 0, 1], I[..., 0, 2]
    d, e, f = I[..., 1, 0], I[..., 1, 1], I[..., 1, 2]
    g, h, k = I[..., 2, 0], I[..., 2, 1], I[..., 2, 2]
    A, B, C = e * k - f * h, f * g - d * k, d * h - e * g
    det = a * A + b * B + c * C
    rows = [[A, c * h - b * k, b * f - c * e], [B, a * k - c * g, c * d - a * f], [C, b * g - a * h, a * e - b * d]]
    adj = jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)
    return adj / det[..., None, None]


def _solve(I, v):
    # I⁻¹ v for I (..., 3, 3) and v (..., 3), batch axes broadcast.
    return _matvec(_inv3(I), v)


# ----------------------------------------------------------------------------------------------------------
# Frames, velocities, energies


def inertia_world(inertia_body, R) -> jax.Array:
    """World-frame inertia tensor ``I_world = R I_body Rᵀ`` (GG III.8, p. 146, with the index typo fixed).

    Parameters
    ----------
    inertia_body : array (..., 3, 3)
        Inertia tensor about the centre of mass in body coordinates (mass × length²), symmetric positive
        definite.
    R : array (..., 3, 3)
        Rotation body → world (e.g. ``quaternion.to_matrix(q)``).

    Returns
    -------
    array (..., 3, 3)
        ``(I_world)_ij = Σ_kl R_ik R_jl (I_body)_kl``. The book prints the inner sum with a repeated ``j``;
        the correct contraction is over two free indices ``k, l``.

    Raises
    ------
    ValueError
        Eagerly, when ``inertia_body`` is not symmetric positive definite or ``R`` is not a rotation
        (``Rᵀ R ≠ 1`` or ``det R ≠ +1``: a scaled ``2·1`` would otherwise give ``4 I`` silently). Under
        ``jit`` nothing is checked and the product ``R I Rᵀ`` of whatever ``R`` is passed comes out.
    """
    I = _inertia(inertia_body)
    R = _rotation(R)
    return R @ I @ jnp.swapaxes(R, -1, -2)


def inertia_world_inv(inertia_body, R) -> jax.Array:
    """Inverse world inertia ``I_world⁻¹ = R I_body⁻¹ Rᵀ``, shape ``(..., 3, 3)`` (GG III.8, p. 146).

    Only the constant body tensor is inverted, so the cost per time step is two matrix products. The
    same checks as :func:`inertia_world` (eagerly, ``R`` must be a rotation; under ``jit`` it is used as given).
    """
    I = _inertia(inertia_body)
    R = _rotation(R)
    return R @ _inv3(I) @ jnp.swapaxes(R, -1, -2)


def principal_frame(inertia_body) -> tuple[jax.Array, jax.Array]:
    """Principal moments and the rotation to the principal axes: ``I_body = R(q_p) diag(m) R(q_p)ᵀ``.

    Parameters
    ----------
    inertia_body : array (..., 3, 3)
        Symmetric positive definite inertia tensor.

    Returns
    -------
    moments : array (..., 3)
        Principal moments in ascending order.
    q_p : array (..., 4)
        Unit quaternion (``w >= 0``) whose matrix has the principal axes as columns (a right-handed frame).
        A state whose body frame has inertia ``inertia_body`` describes the same motion as the state with
        ``q ⊗ q_p`` and inertia ``diag(moments)``, which is what :func:`splitting_step` needs.

    Notes
    -----
    Uses ``jnp.linalg.eigh``; its gradient is undefined where two moments coincide (axisymmetric bodies),
    because the principal axes are not unique there.
    """
    I = _inertia(inertia_body)
    m, V = jnp.linalg.eigh(I)
    det = jnp.linalg.det(V)
    V = V.at[..., :, 2].multiply(jnp.sign(det)[..., None])
    return m, quat.from_matrix(V)


def initial_state(x0, q0, v0, omega0, mass, inertia_body) -> RigidBodyState:
    """Barr's initial conditions: ``P(0) = M v₀`` and ``L(0) = I_world ω₀`` (GG III.8, p. 152).

    Parameters
    ----------
    x0 : array (..., 3)
        Initial centre of mass.
    q0 : array (..., 4)
        Initial attitude; normalised here.
    v0 : array (..., 3)
        Initial linear velocity.
    omega0 : array (..., 3)
        Initial angular velocity, **world** frame (rad / time).
    mass : array (...)
        Mass, > 0.
    inertia_body : array (..., 3, 3)
        Body-frame inertia tensor.

    Returns
    -------
    RigidBodyState
        All fields broadcast to a common batch shape.
    """
    x0, v0, omega0 = _vec3(x0, "x0"), _vec3(v0, "v0"), _vec3(omega0, "omega0")
    q0 = as_float(q0, "q0")
    check_trailing_shape(q0, (4,), "q0")
    mass = _mass(mass)
    I = _inertia(inertia_body)
    q0 = quat.normalize(q0)
    L0 = _matvec(inertia_world(I, quat.to_matrix(q0)), omega0)
    P0 = mass[..., None] * v0
    batch = jnp.broadcast_shapes(x0.shape[:-1], q0.shape[:-1], P0.shape[:-1], L0.shape[:-1])
    return RigidBodyState(
        jnp.broadcast_to(x0, batch + (3,)),
        jnp.broadcast_to(q0, batch + (4,)),
        jnp.broadcast_to(P0, batch + (3,)),
        jnp.broadcast_to(L0, batch + (3,)),
    )


def angular_velocity(state, inertia_body, frame: str = "world") -> jax.Array:
    """Angular velocity ``ω = I_world⁻¹ L`` (``frame="world"``) or ``Ω = I_body⁻¹ Rᵀ L`` (``frame="body"``).

    Parameters
    ----------
    state : RigidBodyState
        One state, a batch, or a trajectory from :func:`simulate`.
    inertia_body : array (..., 3, 3)
        Body-frame inertia tensor.
    frame : {"world", "body"}
        The frame in which the components are expressed. ``ω = R Ω``.

    Returns
    -------
    array (..., 3)
        Radians per unit time.
    """
    s = _state(state)
    I = _inertia(inertia_body)
    if frame not in ("world", "body"):
        raise ValueError(f"frame must be 'world' or 'body', got {frame!r}")
    R = _rot(s)
    omega_body = _solve(I, _matvec(jnp.swapaxes(R, -1, -2), s.L))
    return omega_body if frame == "body" else _matvec(R, omega_body)


def body_angular_momentum(state) -> jax.Array:
    """Angular momentum in body coordinates, ``Π = Rᵀ L``, shape ``(..., 3)``.

    For a free body ``L`` is constant and ``Π`` moves on the sphere ``|Π| = |L|`` along the intersection
    with the energy ellipsoid ``Σ Π_i² / I_i = 2E`` (the polhode).
    """
    s = _state(state)
    return quat.rotate(quat.conjugate(quat.normalize(s.q)), s.L)


def rotational_energy(state, inertia_body) -> jax.Array:
    """Rotational kinetic energy ``½ Lᵀ I_world⁻¹ L = ½ Πᵀ I_body⁻¹ Π``, shape ``(...)``."""
    s = _state(state)
    I = _inertia(inertia_body)
    Pi = body_angular_momentum(s)
    return 0.5 * jnp.sum(Pi * _solve(I, Pi), axis=-1)


def kinetic_energy(state, mass, inertia_body) -> jax.Array:
    """Total kinetic energy ``|P|² / (2M) + ½ Lᵀ I_world⁻¹ L``, shape ``(...)``."""
    s = _state(state)
    mass = _mass(mass)
    return 0.5 * jnp.sum(s.P * s.P, axis=-1) / mass + rotational_energy(s, inertia_body)


# ----------------------------------------------------------------------------------------------------------
# Equations of motion


def state_derivative(state, mass, inertia_body, force=None, torque=None) -> RigidBodyState:
    """Barr's rigid-body ODE (GG III.8, Appendix B, p. 152): the time derivative of ``(x, q, P, L)``.

    Parameters
    ----------
    state : RigidBodyState
        Current state; ``q`` need not be exactly unit (``R`` is built from ``q / |q|``, as Barr's ``q̂``).
    mass : array (...)
        Mass ``M > 0``.
    inertia_body : array (..., 3, 3)
        Body-frame inertia tensor about the centre of mass.
    force, torque : array (..., 3), optional
        Net force on the centre of mass and net torque about it, world frame. Default zero.

    Returns
    -------
    RigidBodyState
        ``(x', q', P', L') = (P / M, ½ (0, ω) ⊗ q, F, T)`` with ``ω = R I_body⁻¹ Rᵀ L``.

    Notes
    -----
    ``½ (0, ω) ⊗ (s, r) = ½ (−ω·r, sω + ω × r)``: Barr's printed formula. With ``q`` unit this gives
    ``R' = [ω]× R``. The derivative is orthogonal to ``q``, so the exact flow keeps ``|q|`` constant.
    Under ``jit`` a non-positive mass or a singular inertia gives inf/NaN.
    """
    s = _state(state)
    mass = _mass(mass)
    I = _inertia(inertia_body)
    omega = angular_velocity(s, I, "world")
    zero = jnp.zeros((), dtype=omega.dtype)
    dq = 0.5 * quat.multiply(jnp.concatenate([jnp.zeros_like(omega[..., :1]), omega], axis=-1), s.q)
    F = zero if force is None else _vec3(force, "force")
    T = zero if torque is None else _vec3(torque, "torque")
    dx = s.P / mass[..., None]
    dP = jnp.broadcast_to(F, jnp.broadcast_shapes(jnp.shape(F), s.P.shape)).astype(s.P.dtype)
    dL = jnp.broadcast_to(T, jnp.broadcast_shapes(jnp.shape(T), s.L.shape)).astype(s.L.dtype)
    return RigidBodyState(dx, dq, dP, dL)


def euler_rhs(omega_body, inertia_body, torque_body=None) -> jax.Array:
    """Euler's equations in the body frame: ``Ω' = I⁻¹ ((I Ω) × Ω + τ)``.

    Parameters
    ----------
    omega_body : array (..., 3)
        Body-frame angular velocity ``Ω``.
    inertia_body : array (..., 3, 3)
        Body-frame inertia tensor (need not be diagonal).
    torque_body : array (..., 3), optional
        Body-frame torque ``τ = Rᵀ T``; default zero.

    Returns
    -------
    array (..., 3)
        ``dΩ/dt``. For principal axes this is ``I₁ Ω₁' = (I₂ − I₃) Ω₂ Ω₃ + τ₁`` and cyclic.

    Notes
    -----
    Equivalent to Barr's ``L' = T`` in the world frame (Goldstein 1980, §5.5): differentiate ``L = R I Ω``
    and use ``R' = R [Ω]×``. The attitude is not part of this ODE; :func:`state_derivative` carries it.
    """
    w = _vec3(omega_body, "omega_body")
    I = _inertia(inertia_body)
    rhs = jnp.cross(_matvec(I, w), w)
    if torque_body is not None:
        rhs = rhs + _vec3(torque_body, "torque_body")
    return _solve(I, rhs)


def _external(f, t, state, name):
    if f is None:
        return None
    if callable(f):
        return _vec3(f(t, state), name)
    return _vec3(f, name)


def _axpy(a, dy, y):
    return jax.tree.map(lambda yi, di: yi + a * di, y, dy)


def rk4_step(
    state,
    h,
    mass,
    inertia_body,
    force=None,
    torque=None,
    t=0.0,
    renormalize: bool = True,
) -> RigidBodyState:
    """One classical Runge–Kutta (RK4) step of Barr's ODE (:func:`state_derivative`).

    Parameters
    ----------
    state : RigidBodyState
        State at time ``t``.
    h : float or array (...)
        Step size (time units); may be negative.
    mass, inertia_body
        As in :func:`state_derivative`.
    force, torque : array (..., 3) or callable ``(t, state) -> (..., 3)``, optional
        World-frame force and torque: constants, or functions evaluated at each RK stage.
    t : float
        Time at the start of the step (passed to callable forces).
    renormalize : bool
        Project ``q`` back to the unit sphere at the end of the step (default). The projection does not
        change the order of the method.

    Returns
    -------
    RigidBodyState
        State at ``t + h``. Global error O(h⁴); with constant force the translational part is exact
        (``x`` is a quadratic polynomial in time).
    """
    s = _state(state)
    mass = _mass(mass)
    I = _inertia(inertia_body)
    h = as_float(h, "h")
    t = as_float(t, "t")

    def f(tt, y):
        return state_derivative(
            y, mass, I, _external(force, tt, y, "force"), _external(torque, tt, y, "torque")
        )

    hb = h[..., None] if h.ndim else h
    k1 = f(t, s)
    k2 = f(t + 0.5 * h, _axpy(0.5 * hb, k1, s))
    k3 = f(t + 0.5 * h, _axpy(0.5 * hb, k2, s))
    k4 = f(t + h, _axpy(hb, k3, s))
    incr = jax.tree.map(lambda a, b, c, d: (a + 2 * b + 2 * c + d) / 6.0, k1, k2, k3, k4)
    out = _axpy(hb, incr, s)
    if renormalize:
        out = out._replace(q=quat.normalize(out.q))
    return out


# ----------------------------------------------------------------------------------------------------------
# Lie–Poisson splitting of the free rigid body

# Strang splitting of H = H1 + H2 + H3: φ1(τ/2) φ2(τ/2) φ3(τ) φ2(τ/2) φ1(τ/2), as (axis, fraction of τ).
_STRANG = ((0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5))


def _strang_free(q, L, moments, tau):
    """Second-order free rotation: the five exact axis flows of ``_STRANG``.

    Each flow of ``H_i = Π_i² / (2 I_i)`` keeps ``Π_i`` constant and turns the body about its ``i``-th axis
    by ``φ = τ Π_i / I_i``: ``q ← q ⊗ (cos φ/2, sin φ/2 e_i)``. The flows run in a ``lax.scan`` over the
    table (axis as a one-hot row) rather than unrolled: XLA's compile time for the unrolled order-4 step's
    derivative is ~20× larger.
    """
    onehot = jnp.asarray([np.eye(3)[a] for a, _ in _STRANG], dtype=q.dtype)
    frac = jnp.asarray([f for _, f in _STRANG], dtype=q.dtype)

    def flow(q, row):
        e, c = row
        Pi = quat.rotate(quat.conjugate(q), L)
        half = 0.5 * c * tau * jnp.sum(Pi * e, axis=-1) / jnp.sum(moments * e, axis=-1)
        dq = jnp.concatenate([jnp.cos(half)[..., None], jnp.sin(half)[..., None] * e], axis=-1)
        return quat.multiply(q, dq), None

    q, _ = jax.lax.scan(flow, q, (onehot, frac))
    return q


def _strang_full(s, tau, mass, moments, F, torque, t):
    hb = tau[..., None] if jnp.ndim(tau) else tau
    L = s.L
    if torque is not None:
        L = L + 0.5 * hb * _external(torque, t, s, "torque")
    q = _strang_free(s.q, L, moments, tau)
    x = s.x + hb * s.P / mass[..., None]
    P = s.P
    if F is not None:
        x = x + 0.5 * hb * hb * F / mass[..., None]
        P = P + hb * F
    out = RigidBodyState(x, q, P, L)
    if torque is not None:
        out = out._replace(L=out.L + 0.5 * hb * _external(torque, t + tau, out, "torque"))
    return out


_YOSHIDA = (1.0 / (2.0 - 2.0 ** (1.0 / 3.0)), -(2.0 ** (1.0 / 3.0)) / (2.0 - 2.0 ** (1.0 / 3.0)))


def splitting_step(
    state,
    h,
    mass,
    inertia_body,
    force=None,
    torque=None,
    t=0.0,
    order: int = 2,
) -> RigidBodyState:
    """One step of the Lie–Poisson splitting integrator for a (nearly) free rigid body.

    The rotational kinetic energy ``H = Σ_i Π_i² / (2 I_i)`` (``Π = Rᵀ L``, principal body axes) is split
    into its three terms. The flow of ``H_i`` alone keeps ``Π_i`` constant and spins the body about its
    ``i``-th principal axis at the constant rate ``Π_i / I_i``: ``q ← q ⊗ (cos φ/2, sin φ/2 e_i)`` with
    ``φ = τ Π_i / I_i``, while the world ``L`` does not change at all. Composing the exact sub-flows
    symmetrically (Strang) gives a second-order, time-reversible, Poisson integrator; Yoshida's triple jump
    gives order 4.

    Parameters
    ----------
    state : RigidBodyState
        State at time ``t``; ``q`` unit.
    h : float or array (...)
        Step size; negative steps run time backwards (the method is symmetric: ``step(step(y, h), −h) = y``
        up to rounding).
    mass : array (...)
        Mass, > 0.
    inertia_body : array (..., 3, 3)
        **Diagonal** body inertia (the body frame must be a principal frame, as for every superquadric;
        otherwise use :func:`principal_frame`). Checked outside ``jit``.
    force : array (..., 3), optional
        A *constant* world force (e.g. gravity ``M g``). The translation is then integrated exactly.
    torque : array (..., 3) or callable ``(t, state) -> (..., 3)``, optional
        Applied as half kicks ``L += ½ h T`` around the free flow (second order, and symplectic for a
        conservative torque). Without a torque ``L`` is never modified.
    t : float
        Time at the start of the step (for a callable torque).
    order : {2, 4}
        Strang splitting (2) or its Yoshida triple-jump composition (4).

    Returns
    -------
    RigidBodyState
        State at ``t + h``.

    Notes
    -----
    Conserved exactly (to rounding): the world angular momentum ``L`` (torque-free), hence ``|Π| = |L|``, and
    each partial energy ``H_i`` over its own sub-step. The total energy is not conserved exactly, but its
    error is O(h^order) and *bounded* for all times (backward error analysis, Hairer–Lubich–Wanner §IX.8),
    whereas RK4's energy error grows linearly with time. References: McLachlan (1993); Dullweber,
    Leimkuhler & McLachlan (1997); Hairer, Lubich & Wanner (2006), §VII.5.
    """
    s = _state(state)
    mass = _mass(mass)
    moments = _diagonal_inertia(inertia_body)
    h = as_float(h, "h")
    t = as_float(t, "t")
    if callable(force):
        raise ValueError("splitting_step needs a constant force array, not a callable")
    F = None if force is None else _vec3(force, "force")
    if order not in (2, 4):
        raise ValueError(f"order must be 2 or 4, got {order!r}")
    if order == 2:
        out = _strang_full(s, h, mass, moments, F, torque, t)
    else:
        g1, g2 = _YOSHIDA
        out = _strang_full(s, g1 * h, mass, moments, F, torque, t)
        out = _strang_full(out, g2 * h, mass, moments, F, torque, t + g1 * h)
        out = _strang_full(out, g1 * h, mass, moments, F, torque, t + (g1 + g2) * h)
    # The exact sub-flows keep |q| = 1; rounding does not (in float32 |q| would random-walk by ~1e-5 per
    # 10³ steps). The projection changes nothing else: L is untouched and the step stays symmetric.
    return out._replace(q=quat.normalize(out.q))


# ----------------------------------------------------------------------------------------------------------
# Trajectories

_METHODS = ("rk4", "split2", "split4")


def simulate(
    state0,
    h,
    n_steps: int,
    mass,
    inertia_body,
    force=None,
    torque=None,
    method: str = "rk4",
    save_every: int = 1,
    t0=0.0,
) -> RigidBodyState:
    """Integrate a rigid body for ``n_steps`` steps of size ``h`` with :func:`jax.lax.scan`.

    Parameters
    ----------
    state0 : RigidBodyState
        Initial state, possibly batched (every field with the same leading batch shape ``B``).
    h : float
        Step size (time units).
    n_steps : int
        Number of steps (static: it fixes the trajectory's length).
    mass, inertia_body, force, torque
        As in :func:`rk4_step` (``method="rk4"``) or :func:`splitting_step` (``"split2"``, ``"split4"``).
    method : {"rk4", "split2", "split4"}
        RK4 on Barr's ODE, or the Lie–Poisson splitting of order 2 or 4.
    save_every : int
        Store every ``save_every``-th state; must divide ``n_steps``.
    t0 : float
        Initial time (for callable forces and torques).

    Returns
    -------
    RigidBodyState
        The trajectory including the initial state: each field has shape ``B + (T, k)`` with
        ``T = n_steps // save_every + 1`` and ``k = 3`` or ``4``; entry ``j`` is the state at time
        ``t0 + j · save_every · h``. (The time axis comes after the batch axes, so ``vmap(simulate)`` and a
        batched ``state0`` give the same layout.)

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from gems.transform import rigid_body as rb
    >>> I = jnp.diag(jnp.array([1.0, 2.0, 3.0]))
    >>> s0 = rb.initial_state(jnp.zeros(3), jnp.array([1.0, 0, 0, 0]), jnp.zeros(3),
    ...                       jnp.array([0.01, 2.0, 0.01]), 1.0, I)
    >>> traj = rb.simulate(s0, 0.01, 2000, 1.0, I, method="split4", save_every=10)
    >>> traj.q.shape
    (201, 4)
    """
    s = _state(state0)
    check_integer(n_steps, "n_steps")
    check_integer(save_every, "save_every")
    if not is_concrete(n_steps) or not is_concrete(save_every):
        raise ValueError("n_steps and save_every must be static Python integers")
    n_steps, save_every = int(n_steps), int(save_every)
    if n_steps < 0:
        raise ValueError(f"n_steps must be >= 0, got {n_steps}")
    if save_every < 1 or n_steps % save_every:
        raise ValueError(f"save_every must be a positive divisor of n_steps={n_steps}, got {save_every}")
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    mass = _mass(mass)
    I = _inertia(inertia_body)
    h = as_float(h, "h")
    t0 = as_float(t0, "t0")
    if h.ndim:
        raise ValueError(f"h must be a scalar, got shape {h.shape}")
    if method == "rk4":
        step = lambda y, t: rk4_step(y, h, mass, I, force, torque, t)  # noqa: E731
    else:
        order = 2 if method == "split2" else 4
        step = lambda y, t: splitting_step(y, h, mass, I, force, torque, t, order=order)  # noqa: E731

    def inner(carry, _):
        y, t = carry
        y_new = jax.tree.map(lambda new, old: new.astype(old.dtype), step(y, t), y)
        return (y_new, t + h), None

    def outer(carry, _):
        carry, _ = jax.lax.scan(inner, carry, None, length=save_every)
        return carry, carry[0]

    t_start = jnp.asarray(t0, dtype=h.dtype)
    _, ys = jax.lax.scan(outer, (s, t_start), None, length=n_steps // save_every)
    traj = jax.tree.map(lambda a, b: jnp.concatenate([a[None], b], axis=0), s, ys)
    return jax.tree.map(lambda a: jnp.moveaxis(a, 0, -2), traj)
