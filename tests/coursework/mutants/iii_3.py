"""Deliberately wrong solutions for the graded exercises of III.3 (keyed by the solution cell's grade id)."""

MUTANTS = {
    # The formula as printed on p. 110: r* divided by s2 tan(psi) instead of s3 tan(psi).
    "iii-3-rowvec-solution": '''
def goldman_rowvec(L_row):
    """Goldman's factors (S, R, H1, H2) of a nonsingular row-vector 3x3 matrix: L_row = S @ R @ H1 @ H2."""
    L_row = np.asarray(L_row, dtype=float)
    u, v, w = L_row
    s1 = np.linalg.norm(u)
    us = u / s1
    vp = v - (v @ us) * us
    s2 = np.linalg.norm(vp)
    vs = vp / s2
    wp = w - (w @ us) * us - (w @ vs) * vs
    s3 = np.linalg.norm(wp)
    ws = wp / s3
    if us @ np.cross(vs, ws) < 0:
        ws, s3 = -ws, -s3
    S = np.diag([s1, s2, s3])
    R = np.stack([us, vs, ws])
    H1 = np.eye(3) + (v @ us) / s2 * np.outer(vs, us)
    H2 = np.eye(3) + np.outer(ws, ((w @ us) * us + (w @ vs) * vs) / s2)
    return S, R, H1, H2
''',
    # A Householder reflection also takes b to a, but it is not a rotation (det = -1).
    "iii-3-rank1-solution": '''
def rank1_factors(L):
    """(sigma, a, b, R) with L = sigma a b^T, |a| = |b| = 1, sigma > 0, R a rotation with R b = a."""
    L = np.asarray(L, dtype=float)
    j = np.argmax(np.linalg.norm(L, axis=0))
    a = L[:, j] / np.linalg.norm(L[:, j])
    row = a @ L
    sigma = np.linalg.norm(row)
    b = row / sigma
    h = b - a
    if np.linalg.norm(h) < 1e-12:
        return sigma, a, b, np.eye(3)
    h = h / np.linalg.norm(h)
    R = np.eye(3) - 2.0 * np.outer(h, h)
    return sigma, a, b, R
''',
}
