"""Face-connected lines in n-D (GG III, II.9): ours vs ``skimage.draw.line_nd`` and an exact rational reference.

``ours``: :func:`gems.numerical.ndline.face_connected_points`, jitted, one batched call for all the lines
(3-D, coordinates in [-20, 20], capacity 120 steps). ``peer`` 1: ``skimage.draw.line_nd(p, q, endpoint=True)``
in a Python loop over the same end points. It is *not* the same job: line_nd draws a 26-connected line (one point
per unit of the longest axis, diagonal moves allowed), so the check compares only what the two share: the end
points, and monotone steps of at most one unit per coordinate. ``peer`` 2: the exact reference, the face crossings
of each segment as ``fractions.Fraction`` sorted in Python; the check asserts that the voxel sequences are equal.
``floor``: reading the end points and writing a buffer of the output's size.

What to expect: ours pays a sequential scan of ``capacity`` steps, each with n - 1 exact 64-bit comparisons built
from 32-bit pieces, for every line at once; line_nd pays Python overhead per line but does less work per line
(fewer points, no connectivity); the rational reference is slower by orders of magnitude.
"""

from __future__ import annotations

from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
from skimage.draw import line_nd

from benchmarks._harness import compare, copy_floor
from gems.numerical.ndline import face_connected_points

SIZES = {"tiny": 20, "full": 2000}
CAPACITY = 120


def _rational(p, q):
    ev = []
    for i, (a, b) in enumerate(zip(p, q)):
        n, s = abs(int(b) - int(a)), (1 if b >= a else -1)
        ev += [(Fraction(2 * k + 1, 2 * n), i, s) for k in range(n)]
    ev.sort(key=lambda e: (e[0], e[1]))
    pts, cur = [tuple(int(x) for x in p)], [int(x) for x in p]
    for _, i, s in ev:
        cur[i] += s
        pts.append(tuple(cur))
    return pts


def run(size: str = "full"):
    n_lines = SIZES[size]
    rng = np.random.default_rng(0)
    p, q = rng.integers(-20, 21, (2, n_lines, 3)).astype(np.int32)
    jp, jq = jnp.asarray(p), jnp.asarray(q)
    ours = jax.jit(lambda a, b: face_connected_points(a, b, CAPACITY))

    def skimage_all():
        return [np.stack(line_nd(p[k], q[k], endpoint=True), axis=1) for k in range(n_lines)]

    def rational_all():
        return [_rational(p[k], q[k]) for k in range(n_lines)]

    def check_comparable(out, peer):
        pts, count = (np.asarray(x) for x in out)
        for k, sk in enumerate(peer):
            path = pts[k, : count[k] + 1]
            assert np.array_equal(path[0], sk[0]) and np.array_equal(path[-1], sk[-1])  # same end points
            for steps in (np.diff(path, axis=0), np.diff(sk, axis=0)):
                assert np.all(np.abs(steps) <= 1) and np.all(steps * np.sign(q[k] - p[k]) >= 0)  # monotone

    def check_exact(out, peer):
        pts, count = (np.asarray(x) for x in out)
        for k, ref in enumerate(peer):
            assert [tuple(v) for v in pts[k, : count[k] + 1].tolist()] == ref

    floor = copy_floor((jp, jq), (n_lines, CAPACITY + 1, 3), np.int32)
    return [
        compare("face-connected lines, 3-D", f"{n_lines}", lambda: ours(jp, jq), "skimage line_nd (26-conn.)",
                skimage_all, floor, check=check_comparable),
        compare("face-connected lines, 3-D", f"{n_lines}", lambda: ours(jp, jq), "exact Fraction sort (Python)",
                rational_all, floor, check=check_exact),
    ]


if __name__ == "__main__":
    from benchmarks._harness import table

    print(table(run()))
