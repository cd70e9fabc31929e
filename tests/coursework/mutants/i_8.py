"""Deliberately wrong solutions for the graded exercises of I.8; each must fail its tests cell."""

MUTANTS = {
    # The photographers' shortcut: hyperfocal distance H = f^2 / (N c) without the "+ f", and the limits
    # H z_f / (H +- z_f). Close (the limits move by a relative f / (H +- z_f), about 0.2 % here) but the blur
    # changes fast near the limits, so there it misses c_max by about 2 % (not to 1e-4), and the near limit at the
    # true hyperfocal distance is not H / 2.
    "i-8-limits-solution": '''
def my_dof_limits(focus_distance, focal_length, f_number, c_max):
    """Near and far depth where the thin-lens blur disc equals c_max; far = inf at or beyond the hyperfocal distance."""
    ### BEGIN SOLUTION
    zf, f, n, c = jnp.broadcast_arrays(*(jnp.asarray(v, jnp.result_type(float, v)) for v in (focus_distance, focal_length, f_number, c_max)))
    h = f * f / (n * c)
    near = h * zf / (h + zf)
    far = jnp.where(zf < h, h * zf / jnp.where(zf < h, h - zf, 1.0), jnp.inf)
    return near, far
    ### END SOLUTION
''',
}
