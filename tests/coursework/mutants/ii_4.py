"""Deliberately wrong solutions for the graded exercises of II.4; each must fail its tests cell."""

MUTANTS = {
    # The gem's own slip, made by a student: the derivative taken at the midpoint instead of over the
    # whole interval, f(c) + f'(c) (X - c). It is a linearisation, not an enclosure: on intervals around
    # the vertex x = 1/2, f'(c) is near 0 and the result collapses onto f(c), missing the values of f
    # near the endpoints. The visible containment test catches it.
    "ii-4-centred-solution": '''
def my_centred_form(x):
    """Enclosure of {s (1 - s) : s in x} by the centred form f(c) + f'(X) (X - c); x an iv.Interval."""
    ### BEGIN SOLUTION
    c = iv.point(iv.midpoint(x))
    fc = iv.mul(c, iv.sub(1.0, c))
    dfc = iv.sub(1.0, iv.mul(2.0, c))
    return iv.add(fc, iv.mul(dfc, iv.sub(x, c)))
    ### END SOLUTION
''',
}
