"""Deliberately wrong solutions for the graded exercise of II.3; each must fail its tests cell."""

MUTANTS = {
    # The sign slip the chapter warns about: the circle is traversed counter-clockwise for a positive twist,
    # as if the ball turned with the hand. The radius is right, so the size of the twist is right, but its
    # sign is wrong: the 5% test on the twist fails at once (visible tests).
    "ii-3-twist-solution": '''
def my_twist_path(phi, R=100.0, n=720):
    """A closed mouse path (n + 1, 2) that the rolling ball turns by phi (radians) about the view axis."""
    ### BEGIN SOLUTION
    poly = n / (2 * np.pi) * np.sin(2 * np.pi / n)
    rho = R * np.sqrt(abs(phi) / (np.pi * poly))
    a = np.linspace(0.0, 2 * np.pi, n + 1) * (np.sign(phi) if phi != 0 else 1.0)
    pts = rho * np.stack([np.cos(a) - 1.0, np.sin(a)], -1)
    pts[-1] = pts[0]
    return jnp.asarray(pts)
    ### END SOLUTION
''',
}
