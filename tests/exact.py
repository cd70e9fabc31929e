"""Exact references shared by the test modules (host Python, no JAX)."""

from __future__ import annotations

from fractions import Fraction


def fraction_det(rows) -> Fraction:
    """Exact determinant of a square matrix of integers or Fractions, by Gaussian elimination with row swaps."""
    a = [[Fraction(x) for x in r] for r in rows]
    n, det = len(a), Fraction(1)
    for c in range(n):
        p = next((r for r in range(c, n) if a[r][c] != 0), None)
        if p is None:
            return Fraction(0)
        if p != c:
            a[c], a[p] = a[p], a[c]
            det = -det
        det *= a[c][c]
        for r in range(c + 1, n):
            f = a[r][c] / a[c][c]
            a[r] = [x - f * y for x, y in zip(a[r], a[c])]
    return det
