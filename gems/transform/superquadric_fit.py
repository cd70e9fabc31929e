"""From a noisy range scan to a physical body: Bayesian fitting of a superellipsoid (GG III.8 + emcee).

A superquadric ellipsoid with known centre and orientation is measured by ``N`` rays from its centre: ray
``i`` has a known unit direction ``p̂_i`` and returns the range ``r_i = ρ_θ(p̂_i) + ε_i`` with
``ε_i ~ N(0, σ²)``. Because Barr's inside–outside function ``F_E = f_E + 1`` (GG III.8, p. 148) is
homogeneous of degree ``2/n``, ``F_E(t p̂) = t^{2/n} F_E(p̂)``, the surface radius along ``p̂`` is exactly

    ρ_θ(p̂) = F_E(p̂)^{−n/2},         θ = (a1, a2, a3, e, n),

so the Gaussian likelihood ``∏ N(r_i; ρ_θ(p̂_i), σ²)`` is *exact*: no algebraic-distance surrogate such as
the usual inside–outside residual ``F_E(x_i) − 1``. (The radius is evaluated by
:func:`gems.transform.superquadric.ellipsoid_radius`, which computes the same number through the degree-1
gauge without overflow.)

With a flat box prior on θ the posterior is explored three ways:

* :func:`fit_map` + :func:`laplace` — the maximum a posteriori point and the Gaussian with covariance
  ``(−∇² log p)⁻¹`` there (``jax.hessian``). Exact for a Gaussian posterior; good with many precise rays.
* :func:`run_emcee` / :func:`sample_posterior` — emcee's ensemble samplers (Foreman-Mackey et al. 2013:
  the affine-invariant stretch move of Goodman & Weare 2010, or differential-evolution moves), fed a
  jitted, vmapped log-posterior (``vectorize=True``), seeded so that runs are reproducible. Needed when the posterior is skewed or piles up against the prior box,
  e.g. a box-like body (``e → 0``) seen by few, noisy rays.
* :func:`grid_posterior_en` — with the radii known, the posterior over ``(e, n)`` is two-dimensional and
  can be evaluated on a grid: an exact reference against which the sampler is checked.

:func:`posterior_mass_inertia` pushes posterior samples through Barr's closed-form volume and inertia
tensor, giving the *uncertainty* of the mass and principal moments a simulator would need.

Float64 is recommended (``jax.config.update("jax_enable_x64", True)`` or ``with jax.enable_x64(True)``):
the MAP and the Hessian need it; the sampler works in float32 too.

References: Barr (1992), GG III.8; Goodman & Weare (2010); Foreman-Mackey et al. (2013); ter Braak (2006);
Nelson et al. (2014); Jaklič, Leonardis & Solina (2000), ch. 2 (superquadric recovery from range data).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import as_float, check_integer, check_trailing_shape, check_values, is_concrete
from gems.transform import superquadric as sq

__all__ = [
    "PARAM_NAMES",
    "DEFAULT_BOUNDS",
    "radial_model",
    "simulate_scan",
    "log_likelihood",
    "log_prior",
    "log_posterior",
    "make_log_posterior",
    "fit_map",
    "laplace",
    "EmceeResult",
    "run_emcee",
    "sample_posterior",
    "posterior_mass_inertia",
    "grid_posterior_en",
    "grid_marginals",
    "marginal_quantiles",
]

PARAM_NAMES = ("a1", "a2", "a3", "e", "n")

#: Flat prior box ``lower < θ <= upper`` for ``θ = (a1, a2, a3, e, n)``: radii in (0, 10], exponents in
#: (0, 2.5] (0 would be the exact box/cylinder limit, where the radius is no longer differentiable in e, n;
#: above 2 the shapes are pinched stars, and 2.5 is a generous cap).
DEFAULT_BOUNDS = (np.zeros(5), np.array([10.0, 10.0, 10.0, 2.5, 2.5]))


# ----------------------------------------------------------------------------------------------------------
# Checks


def _theta(theta, k=5, name="theta"):
    theta = as_float(theta, name)
    check_trailing_shape(theta, (k,), name)
    return theta


def _directions(directions):
    d = as_float(directions, "directions")
    check_trailing_shape(d, (3,), "directions")
    if d.ndim != 2:
        raise ValueError(f"directions must have shape (N, 3), got {tuple(d.shape)}")
    if is_concrete(d):
        norms = np.linalg.norm(np.asarray(d, dtype=np.float64), axis=-1)
        if not np.all(norms > 0):
            raise ValueError("directions must be nonzero")
    return d


def _ranges(ranges, n):
    r = as_float(ranges, "ranges")
    if r.shape != (n,):
        raise ValueError(f"ranges must have shape ({n},) to match directions, got {tuple(r.shape)}")
    return r


def _sigma(sigma):
    sigma = as_float(sigma, "sigma")
    if sigma.ndim:
        raise ValueError(f"sigma must be a scalar, got shape {tuple(sigma.shape)}")
    check_values(lambda s: s > 0, sigma, "sigma (noise standard deviation) must be > 0")
    return sigma


def _bounds(bounds, k=5):
    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    if lo.shape != (k,) or hi.shape != (k,):
        raise ValueError(f"bounds must be two arrays of shape ({k},), got {lo.shape} and {hi.shape}")
    if not np.all(hi > lo):
        raise ValueError("bounds: every upper bound must exceed its lower bound")
    if np.any(lo < 0):
        raise ValueError("bounds: radii and exponents are positive; lower bounds must be >= 0")
    return lo, hi


# ----------------------------------------------------------------------------------------------------------
# The model


def radial_model(theta, directions) -> jax.Array:
    """Exact range from the centre to the surface along each direction, ``ρ_θ(p̂) = F_E(p̂)^{−n/2}``.

    Parameters
    ----------
    theta : array (..., 5)
        ``(a1, a2, a3, e, n)``: principal radii (length units) and Barr's east–west / north–south exponents.
    directions : array (N, 3)
        Ray directions in the body frame (normalised here).

    Returns
    -------
    array (..., N)
        Ranges, length units. Differentiable in θ for ``e, n > 0``.

    Notes
    -----
    ``F_E(x) = (|x/a1|^{2/e} + |y/a2|^{2/e})^{e/n} + |z/a3|^{2/n}`` is homogeneous of degree ``2/n``, so the
    point ``t p̂`` lies on ``F_E = 1`` for ``t = F_E(p̂)^{−n/2}`` (GG III.8, p. 148). Evaluated as
    ``|p̂| / g(p̂)`` with the degree-1 gauge ``g = F_E^{n/2}`` of
    :func:`gems.transform.superquadric.ellipsoid_gauge`, which stays finite for small ``e, n`` in float32.
    """
    theta = _theta(theta)
    d = _directions(directions)
    d = d / jnp.linalg.norm(d, axis=-1, keepdims=True)
    a = theta[..., None, :3]
    e, n = theta[..., None, 3], theta[..., None, 4]
    return sq.ellipsoid_radius(d, a, e, n)


def simulate_scan(key, n_rays: int, theta, sigma):
    """Simulated range scan: uniform random directions on S² and noisy exact ranges.

    Parameters
    ----------
    key : jax.random key
        The only source of randomness (split internally into a direction key and a noise key).
    n_rays : int
        Number of rays ``N``.
    theta : array (5,)
        True ``(a1, a2, a3, e, n)``.
    sigma : float
        Noise standard deviation (length units), > 0.

    Returns
    -------
    directions : array (N, 3)
        Unit vectors, uniform on the sphere (normalised Gaussians), independent of θ.
    ranges : array (N,)
        ``ρ_θ(p̂_i) + σ ε_i`` with ``ε_i ~ N(0, 1)`` (ranges may be negative for absurd ``σ``).
    """
    check_integer(n_rays, "n_rays")
    n_rays = int(n_rays)
    if n_rays < 1:
        raise ValueError(f"n_rays must be >= 1, got {n_rays}")
    theta = _theta(theta)
    if theta.ndim != 1:
        raise ValueError(f"theta must have shape (5,), got {tuple(theta.shape)}")
    sigma = _sigma(sigma)
    kd, kn = jax.random.split(key)
    g = jax.random.normal(kd, (n_rays, 3), dtype=theta.dtype)
    d = g / jnp.linalg.norm(g, axis=-1, keepdims=True)
    r = radial_model(theta, d) + sigma * jax.random.normal(kn, (n_rays,), dtype=theta.dtype)
    return d, r


def log_likelihood(theta, directions, ranges, sigma) -> jax.Array:
    """Gaussian log-likelihood ``Σ log N(r_i; ρ_θ(p̂_i), σ²)``, shape ``(...)`` for ``theta`` of shape ``(..., 5)``.

    Includes the normalising constant ``−N (log σ + ½ log 2π)``, so values for different ``σ`` compare.
    Outside the model's domain (a non-positive radius or exponent) the result is NaN.
    """
    theta = _theta(theta)
    d = _directions(directions)
    r = _ranges(ranges, d.shape[0])
    sigma = _sigma(sigma)
    z = (r - radial_model(theta, d)) / sigma
    n = d.shape[0]
    return -0.5 * jnp.sum(z * z, axis=-1) - n * (jnp.log(sigma) + 0.5 * jnp.log(2 * jnp.pi))


def log_prior(theta, bounds=DEFAULT_BOUNDS) -> jax.Array:
    """Flat box prior: ``−Σ log(upper − lower)`` for ``lower < θ <= upper``, ``−inf`` outside; shape ``(...)``."""
    k = len(np.asarray(bounds[0]))
    theta = _theta(theta, k)
    lo, hi = _bounds(bounds, k)
    return _log_prior(theta, jnp.asarray(lo, theta.dtype), jnp.asarray(hi, theta.dtype))


def _log_prior(theta, lo, hi):
    inside = jnp.all((theta > lo) & (theta <= hi), axis=-1)
    return jnp.where(inside, -jnp.sum(jnp.log(hi - lo)), -jnp.inf)


def _log_post(theta, d, r, sigma, lo, hi, a):
    """The log-posterior on already-checked arrays; every argument is traced (one compilation per shape)."""
    if a is not None:
        full = jnp.concatenate([jnp.broadcast_to(a, theta.shape[:-1] + (3,)).astype(theta.dtype), theta], axis=-1)
        lo5 = jnp.concatenate([jnp.zeros(3, theta.dtype), lo])
        hi5 = jnp.concatenate([jnp.full(3, jnp.inf, theta.dtype), hi])
    else:
        full, lo5, hi5 = theta, lo, hi
    prior = _log_prior(theta, lo, hi)
    # Keep the likelihood's argument inside the domain, so that outside the box −inf (not NaN) comes out
    # and gradients stay finite (the double-where idea, with a clip).
    safe = jnp.clip(full, lo5 + 1e-6, hi5)
    z = (r - sq.ellipsoid_radius(d, safe[..., None, :3], safe[..., None, 3], safe[..., None, 4])) / sigma
    ll = -0.5 * jnp.sum(z * z, axis=-1) - d.shape[0] * (jnp.log(sigma) + 0.5 * jnp.log(2 * jnp.pi))
    return jnp.where(jnp.isfinite(prior), ll + prior, -jnp.inf)


# Module-level compiled kernels: the data, σ and the prior box are arguments, so one compilation serves
# every dataset with the same number of rays (and dtype).
_lp_batched = jax.jit(jax.vmap(_log_post, in_axes=(0, None, None, None, None, None, None)))
_neg_value_and_grad = jax.jit(jax.value_and_grad(lambda *args: -_log_post(*args)))
_hessian = jax.jit(jax.hessian(_log_post))


def _problem(directions, ranges, sigma, bounds, a):
    """Check and convert a problem's data once: ``(d, r, sigma, lo, hi, a, k)`` with unit directions."""
    d = _directions(directions)
    d = d / jnp.linalg.norm(d, axis=-1, keepdims=True)
    r = _ranges(ranges, d.shape[0]).astype(d.dtype)
    s = _sigma(sigma).astype(d.dtype)
    k = 5
    if a is not None:
        a = as_float(a, "a")
        check_trailing_shape(a, (3,), "a")
        if a.ndim != 1:
            raise ValueError(f"a must have shape (3,), got {tuple(a.shape)}")
        check_values(lambda x: x > 0, a, "a (principal radii) must be > 0")
        a = a.astype(d.dtype)
        k = 2
    lo, hi = _bounds(bounds, k)
    return d, r, s, jnp.asarray(lo, d.dtype), jnp.asarray(hi, d.dtype), a, k


def log_posterior(theta, directions, ranges, sigma, bounds=DEFAULT_BOUNDS, a=None) -> jax.Array:
    """Unnormalised log-posterior ``log p(θ | r) = log L(θ) + log prior(θ)``, ``−inf`` outside the box.

    Parameters
    ----------
    theta : array (..., 5), or (..., 2) when ``a`` is given
        ``(a1, a2, a3, e, n)``, or ``(e, n)`` with the radii fixed at ``a``.
    directions, ranges, sigma
        The scan (see :func:`simulate_scan`).
    bounds : (lower, upper)
        Prior box, arrays of shape ``(5,)`` (or ``(2,)`` for ``(e, n)`` when ``a`` is given); default
        :data:`DEFAULT_BOUNDS` (give ``bounds`` explicitly when ``a`` is given).
    a : array (3,), optional
        Known principal radii (the 2-D problem of :func:`grid_posterior_en`).

    Returns
    -------
    array (...)
        Finite inside the box (the likelihood is evaluated at a clipped θ outside it, so no NaN leaks into
        gradients), ``−inf`` outside. Differentiable in θ inside the box.
    """
    if a is not None and bounds is DEFAULT_BOUNDS:
        bounds = (DEFAULT_BOUNDS[0][3:], DEFAULT_BOUNDS[1][3:])
    d, r, s, lo, hi, a, k = _problem(directions, ranges, sigma, bounds, a)
    theta = _theta(theta, k)
    return _log_post(theta, d, r, s, lo, hi, a)


def make_log_posterior(directions, ranges, sigma, bounds=DEFAULT_BOUNDS, a=None) -> Callable:
    """A jitted, vmapped log-posterior for ``emcee.EnsembleSampler(..., vectorize=True)``.

    Returns
    -------
    callable
        ``f(thetas)``: a NumPy array ``(W, k)`` of walker positions (``k = 5``, or 2 with known ``a``) to a
        float64 NumPy array ``(W,)``. The kernel is ``jax.jit(jax.vmap(log_posterior))`` with the data as
        arguments, compiled once per (number of walkers, number of rays).
    """
    if a is not None and bounds is DEFAULT_BOUNDS:
        bounds = (DEFAULT_BOUNDS[0][3:], DEFAULT_BOUNDS[1][3:])
    d, r, s, lo, hi, a, k = _problem(directions, ranges, sigma, bounds, a)
    np_dtype = np.dtype(d.dtype)

    def f(thetas):
        thetas = np.asarray(thetas, dtype=np_dtype)
        if thetas.ndim != 2 or thetas.shape[1] != k:
            raise ValueError(f"expected walker positions of shape (W, {k}), got {thetas.shape}")
        return np.asarray(_lp_batched(thetas, d, r, s, lo, hi, a), dtype=np.float64)

    return f


# ----------------------------------------------------------------------------------------------------------
# MAP and Laplace


def fit_map(directions, ranges, sigma, theta0, bounds=DEFAULT_BOUNDS, a=None, gtol: float = 1e-9):
    """Maximum a posteriori θ (the maximum-likelihood point inside the prior box), by L-BFGS-B.

    Parameters
    ----------
    directions, ranges, sigma, bounds, a
        As in :func:`log_posterior`.
    theta0 : array (5,) or (2,)
        Starting point inside the box.
    gtol : float
        Projected-gradient tolerance passed to :func:`scipy.optimize.minimize`.

    Returns
    -------
    theta_map : jax.Array (5,) or (2,)
        May lie on the prior boundary (then the Laplace approximation is not meaningful).

    Notes
    -----
    Uses ``jax.value_and_grad`` of the negative log-posterior with scipy's bound-constrained quasi-Newton
    method (the bounds are the prior box, shrunk by 1e-6 at the open lower end). Not jit-able as a whole
    (scipy drives the iteration); every function it calls is. Use float64.
    """
    from scipy.optimize import minimize

    if a is not None and bounds is DEFAULT_BOUNDS:
        bounds = (DEFAULT_BOUNDS[0][3:], DEFAULT_BOUNDS[1][3:])
    d, r, s, lo, hi, a, k = _problem(directions, ranges, sigma, bounds, a)
    theta0 = _theta(theta0, k)
    dtype = d.dtype

    def fun(x):
        v, g = _neg_value_and_grad(jnp.asarray(x, dtype=dtype), d, r, s, lo, hi, a)
        return float(v), np.asarray(g, dtype=np.float64)

    lo_np, hi_np = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    res = minimize(
        fun,
        np.clip(np.asarray(theta0, dtype=np.float64), lo_np + 1e-6, hi_np),
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(lo_np + 1e-6, hi_np)),
        options={"gtol": gtol, "ftol": 1e-15, "maxiter": 5000},
    )
    return jnp.asarray(res.x, dtype=dtype)


def laplace(theta_map, directions, ranges, sigma, bounds=DEFAULT_BOUNDS, a=None):
    """Laplace approximation at the MAP: ``N(θ_MAP, (−∇² log p(θ_MAP))⁻¹)``.

    Returns
    -------
    mean : jax.Array (k,)
        ``theta_map``.
    cov : jax.Array (k, k)
        Inverse of the negative Hessian (``jax.hessian``). If the Hessian is not negative definite (the MAP
        is on the prior boundary or the posterior is not locally Gaussian) the result is not a covariance:
        check ``jnp.linalg.eigvalsh(cov) > 0``.
    """
    if a is not None and bounds is DEFAULT_BOUNDS:
        bounds = (DEFAULT_BOUNDS[0][3:], DEFAULT_BOUNDS[1][3:])
    d, r, s, lo, hi, a, k = _problem(directions, ranges, sigma, bounds, a)
    th = _theta(theta_map, k).astype(d.dtype)
    H = _hessian(th, d, r, s, lo, hi, a)
    return th, jnp.linalg.inv(-H)


# ----------------------------------------------------------------------------------------------------------
# emcee


class EmceeResult(NamedTuple):
    """Output of :func:`run_emcee`.

    Attributes
    ----------
    samples : ndarray (S, k)
        Post-burn-in samples, all walkers flattened (``S = (n_steps − n_burn) · n_walkers``).
    chain : ndarray (n_steps, n_walkers, k)
        The full chain, burn-in included.
    log_prob : ndarray (n_steps, n_walkers)
    acceptance : ndarray (n_walkers,)
        Acceptance fraction of each walker (0.2–0.5 is healthy for the stretch move).
    tau : ndarray (k,)
        Integrated autocorrelation time per parameter (emcee's estimator on the post-burn-in chain, computed
        with ``tol=0`` so it never raises); trust it only if ``n_steps − n_burn > 50 · max(tau)``.
    n_burn : int
    """

    samples: np.ndarray
    chain: np.ndarray
    log_prob: np.ndarray
    acceptance: np.ndarray
    tau: np.ndarray
    n_burn: int

    @property
    def n_eff(self) -> np.ndarray:
        """Effective sample size per parameter, ``S / τ``."""
        return self.samples.shape[0] / self.tau


def run_emcee(log_prob: Callable, p0, seed: int, n_steps: int, n_burn: int, moves=None) -> EmceeResult:
    """Run ``emcee.EnsembleSampler`` reproducibly with a vectorised log-probability.

    Parameters
    ----------
    log_prob : callable
        ``(W, k)`` NumPy array → ``(W,)`` (e.g. from :func:`make_log_posterior`).
    p0 : array (W, k)
        Initial walker positions (finite log-probability, linearly independent).
    seed : int
        Seeds the sampler's random state: the run is a deterministic function of ``(log_prob, p0, seed)``.
        (emcee 3.1 draws from a legacy ``numpy.random.RandomState``; it is set through an ``emcee.State``,
        so the global NumPy state is neither used nor changed.)
    n_steps, n_burn : int
        Chain length and the number of initial steps discarded.
    moves : emcee move, optional
        Default: the stretch move (Goodman & Weare 2010).

    Returns
    -------
    EmceeResult
    """
    import emcee

    p0 = np.asarray(p0, dtype=np.float64)
    if p0.ndim != 2:
        raise ValueError(f"p0 must have shape (W, k), got {p0.shape}")
    W, k = p0.shape
    if W < 2 * k:
        raise ValueError(f"emcee needs at least 2k = {2 * k} walkers, got {W}")
    check_integer(n_steps, "n_steps")
    check_integer(n_burn, "n_burn")
    n_steps, n_burn = int(n_steps), int(n_burn)
    if not 0 <= n_burn < n_steps:
        raise ValueError(f"need 0 <= n_burn < n_steps, got n_burn={n_burn}, n_steps={n_steps}")
    lp0 = np.asarray(log_prob(p0))
    if not np.all(np.isfinite(lp0)):
        raise ValueError("every initial walker must have a finite log-probability (inside the prior box)")
    sampler = emcee.EnsembleSampler(W, k, log_prob, vectorize=True, moves=moves)
    state = emcee.State(p0, log_prob=lp0, random_state=np.random.RandomState(seed).get_state())
    sampler.run_mcmc(state, n_steps, progress=False)
    chain = sampler.get_chain()
    tau = np.asarray(emcee.autocorr.integrated_time(chain[n_burn:], tol=0, quiet=True))
    return EmceeResult(
        samples=sampler.get_chain(discard=n_burn, flat=True),
        chain=chain,
        log_prob=sampler.get_log_prob(),
        acceptance=np.asarray(sampler.acceptance_fraction),
        tau=tau,
        n_burn=n_burn,
    )


def sample_posterior(
    directions,
    ranges,
    sigma,
    theta_init,
    seed: int,
    n_walkers: int = 32,
    n_steps: int = 3000,
    n_burn: int = 500,
    bounds=DEFAULT_BOUNDS,
    a=None,
    init_cov=None,
    moves="de",
) -> EmceeResult:
    """MCMC of the superellipsoid posterior: build the log-posterior, start the walkers, run emcee.

    Parameters
    ----------
    directions, ranges, sigma, bounds, a
        As in :func:`log_posterior`.
    theta_init : array (k,)
        Centre of the initial ball (e.g. the MAP), inside the box.
    seed : int
        ``np.random.default_rng(seed)`` draws the initial ball and the seed of emcee's generator.
    n_walkers, n_steps, n_burn : int
        Ensemble size, chain length and burn-in.
    init_cov : array (k, k), optional
        Covariance of the initial ball (e.g. the Laplace covariance); default ``diag((1e-3 θ)²)``. Walkers
        falling outside the prior box are pulled back to ``theta_init`` plus a tiny jitter.
    moves : "de", "stretch" or an emcee move specification
        ``"de"`` (default): emcee's differential-evolution move (ter Braak 2006, in the form of Nelson et
        al. 2014); on these posteriors its autocorrelation time is 2.5–4× shorter than the stretch move's
        (5-D: τ ≈ 20 vs 50 steps). ``"stretch"``: emcee's default affine-invariant stretch move (Goodman &
        Weare 2010). Do **not** add emcee 3.1.6's ``DESnookerMove``: its proposal divides by
        ``sqrt(|x − z|)`` instead of ``|x − z|``, which breaks detailed balance (fixed upstream in emcee pull
        request #531, after 3.1.6); mixed in at 20 % it makes the tails measurably too light, which the
        grid-reference test of this module detects.

    Returns
    -------
    EmceeResult
    """
    import emcee

    if a is not None and bounds is DEFAULT_BOUNDS:
        bounds = (DEFAULT_BOUNDS[0][3:], DEFAULT_BOUNDS[1][3:])
    k = 2 if a is not None else 5
    lo, hi = _bounds(bounds, k)
    theta_init = np.asarray(_theta(theta_init, k), dtype=np.float64)
    rng = np.random.default_rng(seed)
    cov = np.diag((1e-3 * np.abs(theta_init)) ** 2) if init_cov is None else np.asarray(init_cov, np.float64)
    # A ball a tenth of the posterior's size: the stretch move expands it within the burn-in.
    p0 = rng.multivariate_normal(theta_init, 0.01 * cov, size=n_walkers, method="cholesky")
    bad = ~np.all((p0 > lo) & (p0 <= hi), axis=1)
    p0[bad] = theta_init + 1e-6 * rng.standard_normal((int(bad.sum()), k)) * np.maximum(np.abs(theta_init), 1e-3)
    p0 = np.clip(p0, lo + 1e-9, hi)
    if isinstance(moves, str):
        if moves == "de":
            moves = emcee.moves.DEMove()
        elif moves == "stretch":
            moves = None
        else:
            raise ValueError(f"moves must be 'de', 'stretch' or an emcee move, got {moves!r}")
    f = make_log_posterior(directions, ranges, sigma, bounds, a)
    return run_emcee(f, p0, int(rng.integers(2**31 - 1)), n_steps, n_burn, moves=moves)


def posterior_mass_inertia(samples, density=1.0):
    """Push posterior samples of θ through Barr's closed forms: mass and principal moments.

    Parameters
    ----------
    samples : array (S, 5)
        Posterior samples of ``(a1, a2, a3, e, n)``.
    density : float
        Mass per unit volume.

    Returns
    -------
    mass : jax.Array (S,)
        ``density · V_E(a, e, n)`` (GG III.8, p. 141).
    moments : jax.Array (S, 3)
        Principal moments ``(I11, I22, I33)``, the diagonal of
        :func:`gems.transform.superquadric.ellipsoid_inertia` (its off-diagonal entries are 0).
    """
    th = _theta(samples)
    f = jax.jit(
        jax.vmap(
            lambda t: (
                density * sq.ellipsoid_volume(t[:3], t[3], t[4]),
                jnp.diagonal(sq.ellipsoid_inertia(t[:3], t[3], t[4], density)),
            )
        )
    )
    flat = th.reshape(-1, 5)
    m, moments = f(flat)
    return m.reshape(th.shape[:-1]), moments.reshape(th.shape[:-1] + (3,))


# ----------------------------------------------------------------------------------------------------------
# The exact 2-D reference (known radii)


def grid_posterior_en(a, directions, ranges, sigma, e_grid, n_grid, bounds=((0.0, 0.0), (2.5, 2.5))):
    """Normalised posterior density of ``(e, n)`` with the radii known, on a tensor grid.

    Parameters
    ----------
    a : array (3,)
        Known principal radii.
    directions, ranges, sigma
        The scan.
    e_grid, n_grid : array (G_e,), (G_n,)
        Increasing, evenly spaced grids covering the posterior's support.
    bounds : (lower, upper) of shape (2,)
        The prior box for ``(e, n)``.

    Returns
    -------
    density : jax.Array (G_e, G_n)
        ``p(e_i, n_j | r)``, normalised so that ``Σ density · Δe Δn = 1`` (midpoint rule). Evaluated row by
        row (``lax.map`` over e of a ``vmap`` over n) to bound memory.
    """
    a = as_float(a, "a")
    check_trailing_shape(a, (3,), "a")
    eg, ng = as_float(e_grid, "e_grid"), as_float(n_grid, "n_grid")
    if eg.ndim != 1 or ng.ndim != 1 or eg.shape[0] < 2 or ng.shape[0] < 2:
        raise ValueError("e_grid and n_grid must be 1-D with at least 2 points")
    for g, name in ((eg, "e_grid"), (ng, "n_grid")):
        if is_concrete(g):
            dg = np.diff(np.asarray(g, dtype=np.float64))
            if not (np.all(dg > 0) and np.allclose(dg, dg[0], rtol=1e-6)):
                raise ValueError(f"{name} must be increasing and evenly spaced")
    d, r, s, lo, hi, a, _ = _problem(directions, ranges, sigma, bounds, a)
    eg, ng = eg.astype(d.dtype), ng.astype(d.dtype)
    logp = _grid_logp(eg, ng, d, r, s, lo, hi, a)
    logp = logp - jnp.max(logp)
    p = jnp.exp(logp)
    de, dn = eg[1] - eg[0], ng[1] - ng[0]
    return p / (jnp.sum(p) * de * dn)


@jax.jit
def _grid_logp(eg, ng, d, r, s, lo, hi, a):
    def row(e):
        th = jnp.stack([jnp.full_like(ng, e), ng], axis=-1)
        return _log_post(th, d, r, s, lo, hi, a)

    return jax.lax.map(row, eg)


def grid_marginals(density, e_grid, n_grid):
    """Marginal densities of ``e`` and ``n`` from :func:`grid_posterior_en`: arrays ``(G_e,)`` and ``(G_n,)``."""
    density = as_float(density, "density")
    eg, ng = as_float(e_grid, "e_grid"), as_float(n_grid, "n_grid")
    if density.shape != (eg.shape[0], ng.shape[0]):
        raise ValueError(f"density must have shape ({eg.shape[0]}, {ng.shape[0]}), got {tuple(density.shape)}")
    de, dn = eg[1] - eg[0], ng[1] - ng[0]
    return jnp.sum(density, axis=1) * dn, jnp.sum(density, axis=0) * de


def marginal_quantiles(grid, marginal, probs) -> np.ndarray:
    """Quantiles of a 1-D density tabulated at the midpoints ``grid`` (cells of width ``Δ``).

    The CDF is piecewise linear (the density is constant on each cell ``[g_i − Δ/2, g_i + Δ/2]``), so the
    quantile is found by linear interpolation of the cell-edge CDF. Returns a NumPy array like ``probs``.
    """
    g = np.asarray(grid, dtype=np.float64)
    m = np.asarray(marginal, dtype=np.float64)
    probs = np.asarray(probs, dtype=np.float64)
    check_values(lambda p: (p >= 0) & (p <= 1), probs, "probs must lie in [0, 1]")
    dg = g[1] - g[0]
    edges = np.concatenate([[g[0] - dg / 2], g + dg / 2])
    cdf = np.concatenate([[0.0], np.cumsum(m) * dg])
    cdf /= cdf[-1]
    return np.interp(probs, cdf, edges)
