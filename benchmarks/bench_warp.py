"""Warping the unit square (GG III, II.7): ours vs NumPy rejection sampling and ``scipy.stats`` samplers.

Each row draws the same distribution both ways, from scratch (the uniform numbers are part of the job):

* **disk** — ours: :func:`gems.numerical.warp.disk` of ``jax.random.uniform`` points (jitted, float32).
  peer: the textbook alternative the gem replaces, rejection from the square ``[−1, 1]²`` in NumPy
  (draw ``1.3 N`` candidates, keep those inside, top up until ``N``; acceptance π/4).
* **tent** — ours: :func:`~gems.numerical.warp.tent`; peer: ``scipy.stats.triang(c=0.5, loc=-1, scale=2)``,
  the same separable density per axis (scipy inverts the triangular CDF in float64).
* **Phong lobe, n = 10** — ours: :func:`~gems.numerical.warp.phong`; peer: ``cos θ`` from
  ``scipy.stats.beta(n + 1, 1)`` (the law of ``cos θ`` under the lobe is Beta(n + 1, 1)), a uniform
  azimuth, assembled into unit vectors with NumPy.

``floor``: reading a key and writing the output, nothing else. The check compares the two outputs'
laws statistically (two-sample Kolmogorov–Smirnov on a radial or polar coordinate, α = 1e-3, fixed
seeds), since the samples themselves differ.
"""

from __future__ import annotations

import jax
import numpy as np
from scipy import stats as st

from benchmarks._harness import compare, copy_floor
from gems.numerical import warp

SIZES = {"tiny": 10**3, "full": 10**6}
N_PHONG = 10.0


def _same_law(coord):
    def check(ours, peer):
        a, b = coord(np.asarray(ours, np.float64)), coord(np.asarray(peer, np.float64))
        assert a.shape == b.shape, (a.shape, b.shape)
        p = st.ks_2samp(a, b).pvalue
        assert p > 1e-3, f"the two samplers disagree (two-sample KS p = {p:.2g})"

    return check


def _rejection_disk(rng, n):
    out = np.empty((0, 2))
    while len(out) < n:
        c = rng.uniform(-1.0, 1.0, (int(1.3 * (n - len(out))) + 16, 2))
        out = np.concatenate([out, c[np.sum(c * c, axis=1) < 1.0]])
    return out[:n]


def _beta_lobe(rng, n):
    z = st.beta(N_PHONG + 1.0, 1.0).rvs(size=n, random_state=rng)
    phi = rng.uniform(0.0, 2 * np.pi, n)
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)


def run(size: str = "full"):
    n = SIZES[size]
    key = jax.random.key(0)
    kd = jax.random.key_data(key)
    rng = np.random.default_rng(0)

    disk = jax.jit(lambda k: warp.disk(jax.random.uniform(k, (n, 2))))
    tent = jax.jit(lambda k: warp.tent(jax.random.uniform(k, (n, 2))))
    lobe = jax.jit(lambda k: warp.phong(jax.random.uniform(k, (n, 2)), N_PHONG))
    triang = st.triang(0.5, loc=-1.0, scale=2.0)
    return [
        compare(
            "disk (polar warp)", f"{n:.0e}", lambda: disk(key),
            "NumPy rejection from the square", lambda: _rejection_disk(rng, n),
            copy_floor((kd,), (n, 2), np.float32), check=_same_law(lambda p: np.sum(p * p, axis=1)),
        ),
        compare(
            "tent filter (1-|x|)(1-|y|)", f"{n:.0e}", lambda: tent(key),
            "scipy.stats.triang.rvs", lambda: triang.rvs(size=(n, 2), random_state=rng),
            copy_floor((kd,), (n, 2), np.float32), check=_same_law(lambda p: p[:, 0]),
        ),
        compare(
            "Phong lobe n = 10", f"{n:.0e}", lambda: lobe(key),
            "scipy.stats.beta + NumPy", lambda: _beta_lobe(rng, n),
            copy_floor((kd,), (n, 3), np.float32), check=_same_law(lambda d: d[:, 2]),
        ),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
