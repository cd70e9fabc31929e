"""Deliberately wrong solutions for the graded exercises of I.7; each must fail its tests cell."""

MUTANTS = {
    # "plus" done plane by plane like the other operators (an OR per grey plane), the natural guess after
    # seeing that every Table 1 operator works plane by plane. Right for coverage and whenever one side is
    # transparent, but 1 + 1 gives 1 instead of 2 (no carry): the exhaustive real-valued comparison fails.
    "i-7-grey-solution": '''
def composite_grey(op, P, Q):
    """P op Q for 4-level grey bitmaps (alpha, g1, g0), premultiplied; op in bc.OPERATORS or "P plus Q"."""
    pa, p1, p0 = P
    qa, q1, q0 = Q
    if op == "P plus Q":
        return pa | qa, p1 | q1, p0 | q0
    a, g1 = bc.composite(op, (pa, p1), (qa, q1))
    _, g0 = bc.composite(op, (pa, p0), (qa, q0))
    return a, g1, g0
''',
}
