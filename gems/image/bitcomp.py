"""Compositing black-and-white bitmaps with transparency (GG III, I.7, Salesin and Barzel).

Two bit-planes per pixel, ``(alpha, beta)``: ``(1, 0)`` black, ``(1, 1)`` white, ``(0, 0)`` transparent and
``(0, 1)`` undefined. ``alpha`` is coverage and ``beta`` is *premultiplied* whiteness (whiteness times
coverage), which is why ``beta <= alpha``. With coverage restricted to 0 and 1, every Porter–Duff operator
:math:`R = F_P P + F_Q Q` (Porter and Duff 1984; each :math:`F \\in \\{0, 1, \\alpha, 1 - \\alpha\\}`) becomes a
pair of Boolean formulas (the gem's Table 1, AND written as a product, OR as a sum):

=============  =========================  ===============================================
operator       :math:`R_\\alpha`            :math:`R_\\beta`
=============  =========================  ===============================================
clear          0                          0
P              :math:`P_\\alpha`            :math:`P_\\beta`
P over Q       :math:`P_\\alpha + Q_\\alpha`  :math:`P_\\beta + \\bar P_\\alpha Q_\\beta`
P in Q         :math:`P_\\alpha Q_\\alpha`    :math:`Q_\\alpha P_\\beta`
P out Q        :math:`P_\\alpha \\bar Q_\\alpha` :math:`\\bar Q_\\alpha P_\\beta`
P atop Q       :math:`Q_\\alpha`            :math:`Q_\\alpha P_\\beta + \\bar P_\\alpha Q_\\beta`
P xor Q        :math:`P_\\alpha \\oplus Q_\\alpha` :math:`\\bar Q_\\alpha P_\\beta + \\bar P_\\alpha Q_\\beta`
=============  =========================  ===============================================

and the mirrored operators (Q, Q over P, Q in P, Q out P, Q atop P) with P and Q exchanged: twelve in all
(:data:`OPERATORS`). They act on whole words at once, so :func:`composite` works unchanged on ``bool``
pixels and on packed ``uint8``/``uint32`` rows (:mod:`gems.image.bitpack`); every formula keeps zero
padding bits zero. :func:`porter_duff` is the real-valued premultiplied reference; :func:`run_bitblts`
executes a program of in-place raster operations ``dst <- f(src, dst)``, and :func:`search_bitblts` finds the
shortest such programs by breadth-first search over truth tables, for all 16 raster operations or a smaller set
such as the eight :data:`TRANSFER_MODES` (the gem says "two to four" bitblts, without naming the operations).

Exact Boolean arithmetic: jit/vmap-able (batch dimensions lead, the operator name is static); gradients do not
apply. Outside ``jit``, an undefined pixel ``(0, 1)`` in an input raises ``ValueError``; under ``jit`` it is
composited by the same formulas (the result may then be undefined too).

References: Salesin and Barzel (1992), "Compositing black-and-white bitmaps", GG III, I.7, pp. 34-35;
Porter and Duff (1984), "Compositing digital images", SIGGRAPH '84.
"""

from __future__ import annotations

import functools
import jax
import jax.numpy as jnp
import numpy as np

from gems._validate import is_concrete
from gems.image.bitpack import word_bits

__all__ = [
    "OPERATORS",
    "FACTORS",
    "ROP_NAMES",
    "TRANSFER_MODES",
    "encode",
    "decode",
    "is_valid",
    "composite",
    "porter_duff",
    "to_float",
    "PROGRAMS",
    "run_bitblts",
    "search_bitblts",
]

OPERATORS = (
    "clear", "P", "Q", "P over Q", "Q over P", "P in Q", "Q in P",
    "P out Q", "Q out P", "P atop Q", "Q atop P", "P xor Q",
)  # fmt: skip

#: Porter and Duff's fractions (F_P, F_Q) of each operator, as functions of the coverages (aP, aQ).
FACTORS = {
    "clear": lambda ap, aq: (0 * ap, 0 * aq),
    "P": lambda ap, aq: (1 + 0 * ap, 0 * aq),
    "Q": lambda ap, aq: (0 * ap, 1 + 0 * aq),
    "P over Q": lambda ap, aq: (1 + 0 * ap, 1 - ap),
    "Q over P": lambda ap, aq: (1 - aq, 1 + 0 * aq),
    "P in Q": lambda ap, aq: (aq, 0 * aq),
    "Q in P": lambda ap, aq: (0 * ap, ap),
    "P out Q": lambda ap, aq: (1 - aq, 0 * aq),
    "Q out P": lambda ap, aq: (0 * ap, 1 - ap),
    "P atop Q": lambda ap, aq: (aq, 1 - ap),
    "Q atop P": lambda ap, aq: (1 - aq, ap),
    "P xor Q": lambda ap, aq: (1 - aq, 1 - ap),
}

_ALIASES = {op.replace("P", "A").replace("Q", "B"): op for op in OPERATORS}


def _op(op: str) -> str:
    op = _ALIASES.get(op, op)
    if op not in OPERATORS:
        raise ValueError(f"op must be one of {OPERATORS} (or with A, B for P, Q), got {op!r}")
    return op


def _table(op, pa, pb, qa, qb):
    """The Boolean formulas of Table 1 (and their mirror images), on bools or packed words alike."""
    zero = pa & ~pa
    if op == "clear":
        return zero, zero | (qa & ~qa)
    if op == "P":
        return pa, pb
    if op == "Q":
        return qa, qb
    if op in ("P over Q", "Q over P"):
        (a, b), (c, d) = ((pa, pb), (qa, qb)) if op == "P over Q" else ((qa, qb), (pa, pb))
        return a | c, b | (~a & d)
    if op in ("P in Q", "Q in P"):
        (a, b), (c, d) = ((pa, pb), (qa, qb)) if op == "P in Q" else ((qa, qb), (pa, pb))
        return a & c, c & b
    if op in ("P out Q", "Q out P"):
        (a, b), (c, d) = ((pa, pb), (qa, qb)) if op == "P out Q" else ((qa, qb), (pa, pb))
        return a & ~c, ~c & b
    if op in ("P atop Q", "Q atop P"):
        (a, b), (c, d) = ((pa, pb), (qa, qb)) if op == "P atop Q" else ((qa, qb), (pa, pb))
        return c, (c & b) | (~a & d)
    return pa ^ qa, (~qa & pb) | (~pa & qb)  # xor


def _planes(x, name):
    try:
        a, b = x
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a pair (alpha, beta) of planes") from err
    a, b = jnp.asarray(a), jnp.asarray(b)
    for plane in (a, b):
        if plane.dtype != jnp.bool_:
            word_bits(plane.dtype)  # uint8, uint16 or uint32 words, else ValueError
    if a.dtype != b.dtype or a.shape != b.shape:
        raise ValueError(f"{name}'s alpha and beta planes must share shape and dtype, got {a.shape} {a.dtype} and {b.shape} {b.dtype}")
    if is_concrete(a, b) and np.any(np.asarray(~a & b)):
        raise ValueError(f"{name} has undefined pixels (alpha = 0, beta = 1): beta must imply alpha")
    return a, b


def is_valid(alpha, beta) -> jax.Array:
    """Where a pixel (or, for packed words, each bit) is defined: ``beta <= alpha``; shape of the planes."""
    alpha, beta = jnp.asarray(alpha), jnp.asarray(beta)
    if alpha.dtype == jnp.bool_:
        return ~(~alpha & beta)
    return (~alpha & beta) == 0


def encode(img) -> tuple[jax.Array, jax.Array]:
    """Planes of an image with values -1 (transparent), 0 (black) and 1 (white).

    Parameters
    ----------
    img : array_like of int, any shape

    Returns
    -------
    (alpha, beta) : two bool arrays of ``img``'s shape. ``ValueError`` (outside ``jit``) for other values.
    """
    x = jnp.asarray(img)
    if is_concrete(x) and not np.all(np.isin(np.asarray(x), (-1, 0, 1))):
        raise ValueError("img must hold only -1 (transparent), 0 (black) and 1 (white)")
    return x >= 0, x == 1


def decode(alpha, beta) -> jax.Array:
    """Inverse of :func:`encode` for bool planes: int8 -1 / 0 / 1; an undefined pixel decodes as 2."""
    alpha, beta = jnp.asarray(alpha, bool), jnp.asarray(beta, bool)
    return jnp.where(alpha, beta.astype(jnp.int8), jnp.where(beta, 2, -1).astype(jnp.int8))


def composite(op: str, P, Q) -> tuple[jax.Array, jax.Array]:
    """``R = P op Q`` for two-plane bitmaps, with the Boolean formulas of the gem's Table 1.

    Parameters
    ----------
    op : str
        One of :data:`OPERATORS` (``"P over Q"`` …; Porter and Duff's ``"A over B"`` spelling also works).
    P, Q : pairs (alpha, beta)
        Planes of one shape and dtype each (``bool`` pixels, or packed ``uint8``/``uint16``/``uint32`` words);
        P and Q must broadcast against each other.

    Returns
    -------
    (alpha, beta) : the result's planes, broadcast shape, the inputs' dtype.

    Notes
    -----
    Equal, pixel by pixel, to premultiplied Porter–Duff compositing (:func:`porter_duff`) of the decoded
    pixels; never produces the undefined ``(0, 1)`` from defined inputs. Exact; jit/vmap-able; no gradients.
    ``ValueError`` for an unknown operator, mismatched planes or dtypes, shapes that do not broadcast, and
    (outside ``jit``) undefined input pixels.
    """
    op = _op(op)
    pa, pb = _planes(P, "P")
    qa, qb = _planes(Q, "Q")
    if pa.dtype != qa.dtype:
        raise ValueError(f"P and Q must have the same dtype, got {pa.dtype} and {qa.dtype}")
    try:
        shape = jnp.broadcast_shapes(pa.shape, qa.shape)
    except ValueError as err:
        raise ValueError(f"P and Q must broadcast, got shapes {pa.shape} and {qa.shape}") from err
    pa, pb, qa, qb = (jnp.broadcast_to(x, shape) for x in (pa, pb, qa, qb))
    # a handful of bitwise primitives: eager calls share their compiled kernels across the twelve operators,
    # and under an outer jit the formula is traced inline
    return _table(op, pa, pb, qa, qb)


def to_float(alpha, beta, dtype=jnp.float32) -> tuple[jax.Array, jax.Array]:
    """Premultiplied real pixels ``(coverage, premultiplied whiteness)`` of bool planes."""
    return jnp.asarray(alpha, dtype), jnp.asarray(beta, dtype)


def porter_duff(op: str, P, Q):
    """Real-valued premultiplied Porter–Duff compositing: ``R = F_P P + F_Q Q`` for coverage and colour.

    ``P``, ``Q``: pairs ``(alpha, c)`` of float arrays (``c`` premultiplied, ``0 <= c <= alpha <= 1``).
    Returns ``(alpha_R, c_R)``; the fractions are :data:`FACTORS` [op]. Differentiable (it is linear in the
    colours), unlike :func:`composite`.
    """
    op = _op(op)
    (ap, cp), (aq, cq) = P, Q
    fp, fq = FACTORS[op](jnp.asarray(ap), jnp.asarray(aq))
    return fp * ap + fq * aq, fp * cp + fq * cq


# ---------------------------------------------------------------------------------------------------------
# Bitblt programs: in-place raster operations dst <- f(src, dst) on the planes Pa, Pb (read only), Qa, Qb.

PLANES = ("Pa", "Pb", "Qa", "Qb")


def _rop_name(r: int) -> str:
    names = {0: "0", 15: "1", 12: "S", 10: "D", 3: "~S", 5: "~D", 8: "S&D", 14: "S|D", 6: "S^D", 9: "~(S^D)",
             2: "~S&D", 4: "S&~D", 11: "~S|D", 13: "S|~D", 7: "~(S&D)", 1: "~(S|D)"}  # fmt: skip
    return names[r]


#: The 16 raster operations f(S, D), keyed by code r: bit (2 s + d) of r is f(s, d).
ROP_NAMES = {r: _rop_name(r) for r in range(16)}

#: The eight transfer modes of a typical 1980s bitblt (QuickDraw's srcCopy, srcOr, srcXor, srcBic and their notSrc
#: forms): S, S|D, S^D, ~S&D, ~S, ~S|D, ~(S^D), S&D. None of them negates the destination.
TRANSFER_MODES = (12, 14, 6, 2, 3, 11, 9, 8)


def _rop(r, s, d):
    """Apply raster operation ``r`` to bool arrays / packed words / truth-table integers ``s`` and ``d``."""
    out = s & ~s  # zeros of the right type
    if r & 1:
        out = out | (~s & ~d)
    if r & 2:
        out = out | (~s & d)
    if r & 4:
        out = out | (s & ~d)
    if r & 8:
        out = out | (s & d)
    return out


def run_bitblts(program, P, Q):
    """Run ``program``, a sequence of ``(dst, rop, src)`` with dst in {"Qa", "Qb"}, src in :data:`PLANES`, rop a
    code 0-15 (:data:`ROP_NAMES`), on planes ``P = (Pa, Pb)`` and ``Q = (Qa, Qb)``; returns the final ``(Qa, Qb)``.
    Works on bools, packed words and truth-table integers alike (the operations are bitwise)."""
    planes = {"Pa": P[0], "Pb": P[1], "Qa": Q[0], "Qb": Q[1]}
    for dst, rop, src in program:
        if dst not in ("Qa", "Qb") or src not in PLANES or rop not in ROP_NAMES:
            raise ValueError(f"bad bitblt {(dst, rop, src)!r}: dst in Qa, Qb; src in {PLANES}; rop in 0..15")
        planes[dst] = _rop(rop, planes[src], planes[dst])
    return planes["Qa"], planes["Qb"]


#: Bitblt programs for every operator, result in Q, P read only, no temporary (rop codes: :data:`ROP_NAMES`).
#: Minimal: :func:`search_bitblts` finds none shorter. The two 4-blt programs were found by that search.
PROGRAMS = {
    "clear": (("Qa", 0, "Pa"), ("Qb", 0, "Pa")),
    "P": (("Qa", 12, "Pa"), ("Qb", 12, "Pb")),
    "Q": (),
    "P over Q": (("Qb", 2, "Pa"), ("Qb", 14, "Pb"), ("Qa", 14, "Pa")),
    "Q over P": (("Qb", 4, "Qa"), ("Qa", 1, "Pb"), ("Qb", 1, "Qa"), ("Qa", 13, "Pa")),
    "P in Q": (("Qb", 12, "Pb"), ("Qb", 8, "Qa"), ("Qa", 8, "Pa")),
    "Q in P": (("Qa", 8, "Pa"), ("Qb", 8, "Pa")),
    "P out Q": (("Qb", 12, "Pb"), ("Qb", 2, "Qa"), ("Qa", 4, "Pa")),
    "Q out P": (("Qa", 2, "Pa"), ("Qb", 2, "Pa")),
    "P atop Q": (("Qb", 2, "Pa"), ("Qb", 14, "Pb"), ("Qb", 8, "Qa")),
    "Q atop P": (("Qa", 4, "Pb"), ("Qb", 1, "Qa"), ("Qb", 4, "Pa"), ("Qa", 12, "Pa")),
    "P xor Q": (("Qb", 6, "Pb"), ("Qa", 6, "Pa"), ("Qb", 8, "Qa")),
}


def _truth_tables(valid_only: bool):
    """Each plane as an integer truth table over the input cases (9 defined pixel pairs, or all 16)."""
    vals = [(0, 0), (1, 0), (1, 1)] if valid_only else [(0, 0), (0, 1), (1, 0), (1, 1)]
    cases = [(a, b, c, d) for a, b in vals for c, d in vals]
    tt = {name: sum(case[i] << j for j, case in enumerate(cases)) for i, name in enumerate(PLANES)}
    return tt, len(cases)


@functools.lru_cache(maxsize=8)
def search_bitblts(max_blts: int = 3, valid_only: bool = True, rops: tuple = tuple(range(16))):
    """Shortest bitblt programs for every operator, by breadth-first search over truth tables.

    The state is the pair of destination planes ``(Qa, Qb)`` as truth tables over the input cases (the 9
    defined pixel pairs when ``valid_only``, else all 16 bit combinations, undefined ones included); one bitblt
    replaces Qa or Qb by ``f(src, dst)`` for one of the raster operations ``rops`` (codes of :data:`ROP_NAMES`;
    all 16 by default, :data:`TRANSFER_MODES` for an eight-mode bitblt) and a source among Pa, Pb, Qa, Qb.
    P is read only and no temporary bitmap is used. This is one machine model; the gem states none.

    Returns
    -------
    dict
        ``op -> program`` (a tuple of ``(dst, rop, src)``, of minimal length) for every operator reachable within
        ``max_blts`` bitblts, ``op -> None`` for the others.
    """
    tt, ncases = _truth_tables(valid_only)
    mask = (1 << ncases) - 1
    key = lambda qa, qb: (np.asarray(qa, np.int64) << ncases) | np.asarray(qb, np.int64)
    targets = {}
    for op in OPERATORS:
        a, b = _table(op, *(np.int64(tt[p]) for p in PLANES))
        targets.setdefault(int(key(int(a) & mask, int(b) & mask)), []).append(op)
    if not rops or any(r not in ROP_NAMES for r in rops):
        raise ValueError(f"rops must be a non-empty tuple of raster-operation codes 0..15, got {rops!r}")
    moves = [(dst, r, src) for dst in ("Qa", "Qb") for r in rops for src in PLANES]
    start = int(key(tt["Qa"], tt["Qb"]))
    levels = [(np.array([start]), None, None)]  # per depth: states, index of the parent state, move index
    seen = np.array([start])
    for _depth in range(max_blts):
        states = levels[-1][0]
        qa, qb = states >> ncases, states & mask
        vals = {"Pa": np.int64(tt["Pa"]), "Pb": np.int64(tt["Pb"]), "Qa": qa, "Qb": qb}
        cand = np.stack([key(_rop(r, vals[src], vals[dst]) & mask, qb) if dst == "Qa" else
                         key(qa, _rop(r, vals[src], vals[dst]) & mask) for dst, r, src in moves], axis=1)
        flat = cand.ravel()  # index = parent * len(moves) + move
        new, first = np.unique(flat, return_index=True)
        keep = ~np.isin(new, seen)
        new, first = new[keep], first[keep]
        levels.append((new, first // len(moves), first % len(moves)))
        seen = np.union1d(seen, new)
        if all(np.isin(list(targets), seen)):
            break
    found = {}
    for depth, (states, _, _) in enumerate(levels):
        for t, ops in targets.items():
            hit = np.nonzero(states == t)[0]
            for op in ops:
                if hit.size and op not in found:
                    prog, i = [], int(hit[0])
                    for d in range(depth, 0, -1):
                        _, par, mv = levels[d]
                        prog.append(moves[int(mv[i])])
                        i = int(par[i])
                    found[op] = tuple(reversed(prog))
    return {op: found.get(op) for op in OPERATORS}
