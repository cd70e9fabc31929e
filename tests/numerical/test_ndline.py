"""Tests for gems.numerical.ndline (GG III, II.9, Badouel and Wüthrich: face-connected lines in n-D).

Independent references: an exact rational model (the segment's face crossings, sorted by their parameter as
``fractions.Fraction``, ties to the smaller axis); a pure-Python model of the behaviour of the book's ``ndline.c``
as described in the design notes (32-bit wrap-around and its out-of-bounds access included); an exact check that
every voxel meets the segment; and ``skimage.draw.line_nd``.
"""

import functools
import itertools
import math
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from skimage.draw import line_nd

from gems.numerical import ndline as L

CAP = 12  # capacity of the exhaustive checks: |delta_i| <= 4 in up to 3-D


# ---------------------------------------------------------------- references


def rational_steps(p, q, c=1):
    """Exact reference: events (2k + c) / (2 n_i) per axis, sorted by (t, axis). c = 1: voxel faces; c = 2: printed."""
    ev = []
    for i, (a, b) in enumerate(zip(p, q)):
        n = abs(int(b) - int(a))
        s = 1 if b >= a else -1
        ev += [(Fraction(2 * k + c, 2 * n), i, s) for k in range(n)]
    ev.sort(key=lambda e: (e[0], e[1]))
    return [(i, s) for _, i, s in ev]


def wrap32(x):
    return (int(x) + 2**31) % 2**32 - 2**31


def cdiv(a, b):  # C integer division truncates toward zero
    qt = abs(a) // abs(b)
    return qt if (a >= 0) == (b > 0) else -qt


class NdlineC:
    """Model of ndline.c's Init/Incr (not its code): int32 arithmetic, the product of the lengths as common multiple,
    and the memory just before D[] modelled, so that the final call's D[-1] access can be observed."""

    def __init__(self, p, q, bits32=True, fixed=False):
        w = wrap32 if bits32 else int
        self.w, self.fixed = w, fixed
        n = len(p)
        self.S = [1 if b - a >= 0 else -1 for a, b in zip(p, q)]
        self.N = [abs(int(b) - int(a)) for a, b in zip(p, q)]
        cm = 1
        for x in self.N:
            if x:
                cm = w(cm * x)
        self.cm, self.D = cm, [0] * n
        for i in range(n):
            if self.N[i] == 0:
                self.D[i] = w(2 * cm)
            else:
                self.D[i] = cdiv(cm, self.N[i])
                self.N[i] = w(2 * self.D[i])
        self.out_of_bounds = []  # (what, index) accesses outside D[0..n-1]

    def incr(self):
        d, mn = -1, self.w(2 * self.cm)
        for i in range(len(self.D)):
            if self.D[i] < mn:
                mn, d = self.D[i], i
        if d < 0:
            if not self.fixed:  # the C executes D[*d] += N[*d] and *s = S[*d] with *d == -1
                self.out_of_bounds.append(("D", d))
            return -1, 0
        self.D[d] = self.w(self.D[d] + self.N[d])
        return d, self.S[d]

    def run(self, limit):
        steps = []
        while len(steps) < limit:
            d, s = self.incr()
            if d < 0:
                break
            steps.append((d, s))
        return steps


def voxel_meets_segment(v, p, q):
    """Exactly: the closed unit cube centred at lattice point v meets the segment p-q."""
    lo, hi = Fraction(0), Fraction(1)
    for vi, a, b in zip(v, p, q):
        d = int(b) - int(a)
        if d == 0:
            if abs(int(vi) - int(a)) > Fraction(1, 2):
                return False
            continue
        t1, t2 = Fraction(2 * (int(vi) - int(a)) - 1, 2 * d), Fraction(2 * (int(vi) - int(a)) + 1, 2 * d)
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    return lo <= hi


def as_list(line, k=None):
    ax, sg, m = (np.asarray(x) for x in line)
    if k is not None:
        ax, sg, m = ax[k], sg[k], m[k]
    m = int(m)
    return [(int(a), int(s)) for a, s in zip(ax[:m], sg[:m])]


@functools.cache
def exhaustive(n):
    """Every line with |delta_i| <= 4 in n = 2 or 3 dimensions; the 2-D ones as 3-D lines with a constant third
    coordinate (a zero-length axis, which never steps), so that both share one compiled shape."""
    deltas = np.array(list(itertools.product(range(-4, 5), repeat=n)), np.int32)
    deltas = np.pad(deltas, ((0, 0), (0, 3 - n)))
    p = np.zeros_like(deltas) + np.arange(1, 4, dtype=np.int32)  # not the origin
    return p, p + deltas, L.face_connected_steps(p, p + deltas, CAP)


@functools.cache
def random_lines(n, count=150, span=15):
    r = np.random.default_rng(n)
    p = r.integers(-50, 50, (count, n)).astype(np.int32)
    q = p + r.integers(-span, span + 1, (count, n)).astype(np.int32)
    return p, q, L.face_connected_steps(p, q, n * span)


# ---------------------------------------------------------------- agreement with the references


@pytest.mark.parametrize("n", (2, 3))
def test_exhaustive_small_lines_equal_the_rational_order_and_the_c_model(n):
    p, q, line = exhaustive(n)
    for k in range(len(p)):
        ours = as_list(line, k)
        assert ours == rational_steps(p[k], q[k]), (p[k], q[k])
        c = NdlineC(p[k], q[k])
        assert ours == c.run(100), (p[k], q[k])


@pytest.mark.parametrize("n", (4, 5))
def test_random_lines_in_4d_and_5d_equal_the_rational_order_and_the_c_model(n):
    p, q, line = random_lines(n)
    for k in range(len(p)):
        ours = as_list(line, k)
        assert ours == rational_steps(p[k], q[k])
        assert ours == NdlineC(p[k], q[k]).run(10**4)


def test_printed_definition_is_a_different_order_and_the_c_code_follows_the_faces():
    # n = (1, 3): the faces give axes 1, 0, 1, 1; the printed definition t = h / n_i gives 1, 1, 0, 1
    f = L.face_connected_steps(jnp.array([0, 0]), jnp.array([1, 3]), 4)
    g = L.face_connected_steps(jnp.array([0, 0]), jnp.array([1, 3]), 4, rule="printed")
    assert np.asarray(f.axis).tolist() == [1, 0, 1, 1] and np.asarray(g.axis).tolist() == [1, 1, 0, 1]
    assert [d for d, _ in NdlineC([0, 0], [1, 3]).run(10)] == [1, 0, 1, 1]
    # over all small 2-D and 3-D lines: the C model always agrees with the faces, often not with the definition
    agree_faces = agree_printed = total = 0
    for n in (2, 3):
        p, q, _ = exhaustive(n)
        printed = L.face_connected_steps(p, q, CAP, rule="printed")
        for k in range(len(p)):
            c = NdlineC(p[k], q[k]).run(100)
            total += 1
            agree_faces += c == rational_steps(p[k], q[k], c=1)
            agree_printed += c == as_list(printed, k)
            assert as_list(printed, k) == rational_steps(p[k], q[k], c=2)
    assert agree_faces == total and agree_printed < 0.75 * total


# ---------------------------------------------------------------- properties of the path


@pytest.mark.parametrize("n", (2, 3, 4))
def test_path_is_face_connected_ends_at_q_and_every_voxel_meets_the_segment(n):
    p, q = (exhaustive(n) if n < 4 else random_lines(n))[:2]
    cap = CAP if n < 4 else n * 15
    pts, m = L.face_connected_points(p, q, cap)
    pts, m = np.asarray(pts), np.asarray(m)
    assert np.array_equal(m, np.abs(q - p).sum(1))
    for k in range(len(p)):
        path = pts[k, : m[k] + 1]
        assert np.array_equal(path[0], p[k]) and np.array_equal(path[-1], q[k])
        assert np.all(np.abs(np.diff(path, axis=0)).sum(1) == 1)  # one unit step on one axis
        assert np.all(pts[k, m[k] + 1 :] == q[k])  # the buffer is padded with the end point
        if k % 3 == 0:
            assert all(voxel_meets_segment(v, p[k], q[k]) for v in path)


def test_steps_of_each_axis_are_as_evenly_spaced_as_possible():
    # between two consecutive steps on axis i there are floor or ceil(n_j / n_i) steps on axis j (or one
    # fewer/more at ties): the "uniform distribution" of directions of p. 91
    p, q, line = random_lines(4)
    for k in range(len(p)):
        steps = [a for a, _ in as_list(line, k)]
        lengths = np.abs(q[k] - p[k])
        for i, j in itertools.permutations(range(4), 2):
            pos = [t for t, a in enumerate(steps) if a == i]
            if lengths[i] < 2 or lengths[j] == 0:
                continue
            between = [sum(1 for a in steps[s + 1 : e] if a == j) for s, e in zip(pos, pos[1:])]
            r = lengths[j] / lengths[i]
            assert all(math.floor(r) - 1 <= b <= math.ceil(r) + 1 for b in between)
            assert max(between) - min(between) <= 2


def test_reversal_gives_the_reversed_path_unless_a_tie_is_broken():
    p, q, fwd = exhaustive(3)
    back = L.face_connected_points(q, p, CAP)[0]
    pts = np.asarray(L.face_connected_points(p, q, CAP)[0])
    back = np.asarray(back)
    ties = reversed_equal = 0
    for k in range(len(p)):
        m = int(np.abs(q[k] - p[k]).sum())
        ev = sorted(Fraction(2 * j + 1, 2 * abs(int(d))) for d in (q[k] - p[k]) for j in range(abs(int(d))))
        has_tie = len(set(ev)) < len(ev)
        same = np.array_equal(pts[k, : m + 1], back[k, : m + 1][::-1])
        ties += has_tie
        reversed_equal += same
        if not has_tie:
            assert same, (p[k], q[k])
    assert 0 < ties and reversed_equal < len(p)  # ties happen, and then the tie rule breaks the symmetry


# ---------------------------------------------------------------- scikit-image's line_nd


def test_skimage_line_nd_agrees_on_endpoints_and_monotone_steps_but_not_connectivity():
    r = np.random.default_rng(7)
    p3, q3 = r.integers(-20, 21, (2, 200, 3))
    p2, q2 = r.integers(-20, 21, (2, 200, 2))
    ours3 = np.asarray(L.face_connected_points(p3, q3, 120)[0])
    pad = lambda x: np.pad(x, ((0, 0), (0, 1)))  # the 2-D lines as 3-D lines in the plane z = 0: one compiled shape
    ours2 = np.asarray(L.face_connected_points(pad(p2), pad(q2), 120)[0])[..., :2]
    not_subset_3d = 0
    for p, q, ours in ((p2, q2, ours2), (p3, q3, ours3)):
        for k in range(len(p)):
            sk = np.stack(line_nd(p[k], q[k], endpoint=True), axis=1)
            assert np.array_equal(sk[0], p[k]) and np.array_equal(sk[-1], q[k])  # same end points
            steps = np.diff(sk, axis=0)
            assert len(sk) == np.abs(q[k] - p[k]).max() + 1  # one point per unit of the longest axis ...
            assert np.all(np.abs(steps) <= 1) and np.all(steps * np.sign(q[k] - p[k]) >= 0)  # ... monotone
            m = int(np.abs(q[k] - p[k]).sum())
            ours_set = {tuple(v) for v in ours[k, : m + 1]}
            if np.abs(steps).sum(1).max(initial=0) > 1:
                assert m + 1 > len(sk)  # diagonal steps: not face-connected, fewer voxels than ours
            if len(p[0]) == 2:
                assert {tuple(v) for v in sk} <= ours_set  # in 2-D its cells are among ours
            else:
                not_subset_3d += not {tuple(v) for v in sk} <= ours_set
    assert not_subset_3d > 0  # in 3-D they are not always (edge ties are rounded differently)


# ---------------------------------------------------------------- the C code's defects, fixed


def test_c_code_reads_and_writes_d_minus_1_on_the_final_call_and_ours_does_not():
    c = NdlineC([0, 0, 0], [2, -1, 3])
    steps = c.run(100)
    assert len(steps) == 6 and c.out_of_bounds == [("D", -1)]
    fixed = NdlineC([0, 0, 0], [2, -1, 3], fixed=True)
    assert fixed.run(100) == steps and fixed.out_of_bounds == []
    # ours: fixed-size buffer, the steps after the end are marked (-1, 0), the end point is kept
    line = L.face_connected_steps(jnp.array([0, 0, 0]), jnp.array([2, -1, 3]), 9)
    assert as_list(line) == steps
    assert np.asarray(line.axis)[6:].tolist() == [-1] * 3 and np.asarray(line.sign)[6:].tolist() == [0] * 3


def test_product_common_multiple_overflows_int32_and_ours_stays_exact():
    p, q = [0, 0, 0, 0], [300, -300, 299, 301]
    assert 300 * 300 * 299 * 301 > 2**31  # the C's common multiple
    c_steps = NdlineC(p, q, bits32=True).run(10**4)
    exact = rational_steps(p, q)
    assert NdlineC(p, q, bits32=False).run(10**4) == exact  # with unbounded integers the C's scheme is right
    assert c_steps != exact  # with 32-bit integers it is not
    ours = L.face_connected_steps(jnp.array(p), jnp.array(q), 1200)
    assert as_list(ours) == exact


def test_c_code_fails_already_when_twice_the_product_overflows():
    # the product 1.25e9 fits in int32, but Incr's running minimum starts at 2 cm = 2.5e9 (and the counters end at
    # 2 cm + cm / n_i), which wrap: the C's limit is about 2^30, not 2^31
    p, q = [0, 0, 0, 0], [250, -250, 200, 100]
    cm = 250 * 250 * 200 * 100
    assert 2**30 < cm < 2**31 - 1 and 2 * cm > 2**31 - 1
    exact = rational_steps(p, q)
    assert NdlineC(p, q, bits32=False).run(10**4) == exact
    assert NdlineC(p, q, bits32=True).run(10**4) == []  # the wrapped 2 cm is negative: no counter is below it
    assert as_list(L.face_connected_steps(jnp.array(p), jnp.array(q), 1200)) == exact  # same shape as above


def test_long_lines_whose_cross_products_overflow_int32():
    # (2k + 1) * n_j reaches 2 * 70000 * 69999 > 2^32: plain int32 cross-multiplication would wrap
    p, q = np.array([5, -7]), np.array([70005, 69992])
    m = 139999
    line = L.face_connected_steps(jnp.asarray(p), jnp.asarray(q), m)
    ax = np.asarray(line.axis)
    lengths = np.abs(q - p)
    lcm = math.lcm(*lengths)
    key = [((2 * k + 1) * (lcm // lengths[i]), i) for i in range(2) for k in range(lengths[i])]  # exact integers
    assert ax.tolist() == [i for _, i in sorted(key)]
    assert int(line.count) == m and not bool(line.overflow)


# ---------------------------------------------------------------- edge cases, capacity, bad inputs, jit


def test_edge_cases():
    same = L.face_connected_steps(jnp.array([3, -2, 7]), jnp.array([3, -2, 7]), 4)
    assert int(same.count) == 0 and np.all(np.asarray(same.axis) == -1) and np.all(np.asarray(same.sign) == 0)
    one = L.face_connected_steps(jnp.array([0, 5, 0]), jnp.array([0, 1, 0]), 4)
    assert as_list(one) == [(1, -1)] * 4
    neg = L.face_connected_points(jnp.array([0, 0]), jnp.array([-1, -3]), 4)[0]
    assert np.asarray(neg).tolist() == [[0, 0], [0, -1], [-1, -1], [-1, -2], [-1, -3]]
    assert L.face_connected_steps(jnp.array([0]), jnp.array([-3]), 3).axis.tolist() == [0, 0, 0]  # 1-D


def test_capacity_overflow_is_reported_and_the_prefix_is_right():
    full = L.face_connected_steps(jnp.array([0, 0, 0]), jnp.array([4, 3, -2]), 9)
    part = L.face_connected_steps(jnp.array([0, 0, 0]), jnp.array([4, 3, -2]), 5)
    assert int(part.count) == 9 and bool(part.overflow) and not bool(full.overflow)
    assert np.array_equal(np.asarray(part.axis), np.asarray(full.axis)[:5])


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="integer coordinates"):
        L.face_connected_steps(jnp.array([0.5, 0.0]), jnp.array([1.0, 2.0]), 4)
    with pytest.raises(ValueError, match="same dimension"):
        L.face_connected_steps(jnp.array([0, 0]), jnp.array([1, 2, 3]), 4)
    with pytest.raises(ValueError, match="capacity"):
        L.face_connected_steps(jnp.array([0, 0]), jnp.array([1, 2]), 0)
    with pytest.raises(ValueError, match="capacity"):
        L.face_connected_steps(jnp.array([0, 0]), jnp.array([1, 2]), 2.0)
    with pytest.raises(ValueError, match="rule"):
        L.face_connected_steps(jnp.array([0, 0]), jnp.array([1, 2]), 4, rule="centre")
    with pytest.raises(ValueError, match="lattice point"):
        L.face_connected_steps(3, 4, 4)
    with pytest.raises(ValueError, match="2\\^31"):
        L.face_connected_steps(np.array([-(2**30), 0]), np.array([2**30 + 5, 0]), 4)
    with pytest.raises(ValueError, match="integers"):
        L.face_connected_steps(jnp.array([1j, 0]), jnp.array([1, 2]), 4)


def test_lines_of_2_to_the_31_steps_or_more_are_rejected_and_flagged_under_jit():
    big = 2**31 - 1  # each length is allowed, their sum m is not an int32
    with pytest.raises(ValueError, match="2\\^31"):
        L.face_connected_steps(np.array([0, 0]), np.array([big, big]), 4)
    with pytest.raises(ValueError, match="2\\^31"):
        L.face_connected_points(np.array([0, 0, 0]), np.array([big, big, 2]), 4)
    # under jit nothing can be raised: the count saturates at 2^31 - 1, so the truncation is still reported
    line = jax.jit(lambda a, b: L.face_connected_steps(a, b, 4))(jnp.array([0, 0]), jnp.array([big, big]))
    assert int(line.count) == 2**31 - 1 and bool(line.overflow)
    assert np.asarray(line.axis).tolist() == [0, 1, 0, 1]  # the prefix is still right (ties to the smaller axis)
    one = L.face_connected_steps(np.array([0, 0]), np.array([big, 0]), 4)  # the longest legal line
    assert int(one.count) == big and bool(one.overflow) and np.asarray(one.axis).tolist() == [0] * 4


def test_coordinates_that_are_not_finite_int32_values_raise():
    for p, q in [
        (np.array([2**33, 0]), np.array([2**33 + 3, 0])),  # int64 beyond int32: would wrap silently
        (np.array([2**32 - 5, 0], np.uint32), np.array([2**32 - 2, 0], np.uint32)),
        (np.array([1e10, 0.0]), np.array([1e10 + 2, 0.0])),  # floats beyond int32: would saturate
        (np.array([-(2**31) - 1, 0]), np.array([0, 0])),
    ]:
        with pytest.raises(ValueError, match="int32"):
            L.face_connected_steps(p, q, 4)
    for bad in (np.inf, -np.inf, np.nan):
        with pytest.raises(ValueError, match="finite"):
            L.face_connected_points(np.array([bad, 0.0]), np.array([0.0, 0.0]), 4)
    with pytest.raises(ValueError, match="dimension"):
        L.face_connected_steps(np.zeros(0, np.int32), np.zeros(0, np.int32), 4)
    with pytest.raises(ValueError, match="integers"):
        L.face_connected_steps(np.array(["a", "b"]), np.array([1, 2]), 4)
    # the extremes of int32 are fine when the line itself is short
    lo, hi = -(2**31), 2**31 - 1
    assert as_list(L.face_connected_steps(np.array([lo, hi]), np.array([lo + 1, hi - 2]), 4)) == [(1, -1), (0, 1), (1, -1)]


def test_jit_vmap_and_broadcasting_agree_with_the_batched_call():
    p, q, line = exhaustive(2)
    jitted = jax.jit(lambda a, b: L.face_connected_steps(a, b, CAP))
    vm = jax.vmap(lambda a, b: L.face_connected_steps(a, b, CAP))
    for other in (jitted(p, q), vm(jnp.asarray(p), jnp.asarray(q))):
        for a, b in zip(other, line):
            assert np.array_equal(np.asarray(a), np.asarray(b))
    one = L.face_connected_steps(p[0], q, CAP)  # one start point against many end points
    assert one.axis.shape == (len(q), CAP)
    assert as_list(one, 5) == rational_steps(p[0], q[5])
    # float inputs with integral values are accepted outside jit
    assert as_list(L.face_connected_steps(np.array([0.0, 0.0]), np.array([1.0, 3.0]), 4)) == [(1, 1), (0, 1), (1, 1), (1, 1)]


def test_2d_equals_the_classical_4_connected_line():
    # the classical rule: move to the neighbour (right or up) closer to the line, ties to x (first quadrant;
    # the others follow by symmetry of the sign handling)
    def classical(nx, ny):
        x = y = 0
        out = []
        while (x, y) != (nx, ny):
            if y == ny or (x < nx and abs(ny * (x + 1) - nx * y) <= abs(ny * x - nx * (y + 1))):
                x += 1
                out.append(0)
            else:
                y += 1
                out.append(1)
        return out

    ends = np.array(list(itertools.product(range(25), repeat=2)), np.int32)
    walk = np.asarray(L.face_connected_steps(np.zeros_like(ends), ends, 48).axis)
    for k, (a, b) in enumerate(ends.tolist()):
        assert walk[k, : a + b].tolist() == classical(a, b), (a, b)


def test_counters_start_at_n_prime_and_end_at_2l_plus_n_prime():
    # with l the common multiple and n'_i = l / n_i: d_i starts at n'_i (half the increment 2 n'_i) and, after the
    # n_i steps of axis i, ends at (2 n_i + 1) n'_i = 2 l + n'_i >= 2 l
    for p, q in [([0, 0, 0], [3, -5, 4]), ([1, 2, 3, 4], [7, -1, 3, 9])]:
        c = NdlineC(p, q, bits32=False)
        lens = [abs(b - a) for a, b in zip(p, q)]
        start = list(c.D)
        c.run(100)
        for i, n in enumerate(lens):
            if n:
                assert start[i] == c.cm // n and c.N[i] == 2 * (c.cm // n)
                assert c.D[i] == 2 * c.cm + c.cm // n
            else:
                assert c.D[i] == 2 * c.cm
