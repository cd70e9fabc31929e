chapter: II.7
title: Nonuniform random point sets via warping
pages: "80-83"
tests:
  - tests/numerical/test_warp.py
benchmarks: [bench_warp]
claims:
  - id: ii-7-warping-idea
    page: 80
    source: gem
    claim: A transformation can take equidistributed points of the unit square to points of another sampling space (a lens, a filter's support) with a desired density, keeping them approximately equidistributed.
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_jittered_uv_has_one_point_per_cell
    section: The idea
  - id: ii-7-inverse-cdf
    page: 82
    source: gem
    claim: For a one-dimensional density f on [a, b] with distribution function F, alpha = F^-1(xi) has density f when xi is uniform on [0, 1].
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_tent_matches_scipy_triang
      - tests/numerical/test_warp.py::test_conditional_method_correct_passes_book_rule_fails
    section: "One dimension: invert the distribution function"
  - id: ii-7-numerical-inverse
    page: 82
    source: gem
    claim: If F is not analytically invertible, numerical methods suffice, since every distribution function has an inverse.
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_conditional_method_correct_passes_book_rule_fails
    section: The general two-dimensional method
  - id: ii-7-conditional-rule
    page: 82
    source: gem
    claim: For a two-dimensional density, choose x from the marginal F(x, d), then y according to F(x_i, y)/F(x_i, d), with F(x, y) the double integral of f over [a, x] x [c, y].
    status: corrected
    correction: The second step must use the conditional distribution at x = x_i, $\int_c^y f(x_i, y')\,dy' / \int_c^d f(x_i, y')\,dy'$; the printed ratio is the law of y given X ≤ x_i. For the non-separable f = (3/2)(x² + y²) the printed rule fails the Jacobian identity and the χ² test. It is right for separable densities.
    tests:
      - tests/numerical/test_warp.py::test_counterexample_in_exact_rationals
      - tests/numerical/test_warp.py::test_book_conditional_counterexample_x_plus_y
      - tests/numerical/test_warp.py::test_the_naive_disk_and_the_book_rule_fail_the_jacobian_check
      - tests/numerical/test_warp.py::test_conditional_method_correct_passes_book_rule_fails
    section: Errata
  - id: ii-7-separable
    page: 82
    source: gem
    claim: If the density is separable, the one-dimensional technique can be used on each dimension.
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_the_naive_disk_and_the_book_rule_fail_the_jacobian_check
    section: "Two dimensions: the marginal, then the conditional"
  - id: ii-7-disk
    page: 81
    source: gem
    claim: "Disk of radius R, density 1/(pi R^2): theta = 2 pi u, r = R sqrt(v)."
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_disk_polar_and_concentric_pass_naive_fails
    section: Table 1, derived
  - id: ii-7-annulus-sector
    page: 81
    source: gem
    claim: "Sector of an annulus, density 2/((theta2 - theta1)(r2^2 - r1^2)): theta = theta1 + u(theta2 - theta1), r = sqrt(r1^2 + v(r2^2 - r1^2))."
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_annulus_sector_marginals
    section: Table 1, derived
  - id: ii-7-phong
    page: "81-82"
    source: gem
    claim: "Phong density (n + 1)/(2 pi) cos^n theta on the hemisphere: theta = arccos((1 - u)^(1/(n+1))), phi = 2 pi v (Table 1 and Eq. (6))."
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_phong_lobe_marginals_and_mean
      - tests/numerical/test_warp.py::test_phong_n0_is_the_uniform_hemisphere_and_large_n_is_rayleigh
    section: Table 1, derived
  - id: ii-7-phong-separable
    page: 82
    source: gem
    claim: The marginal densities of the Phong density in (theta, phi) separate, so a pair of uniform numbers is transformed independently.
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_phong_lobe_marginals_and_mean
    section: Testing the warps statistically
  - id: ii-7-solid-angle
    page: 82
    source: gem
    claim: The distribution function of a directional density carries a sin theta factor because d omega = sin theta d theta d phi.
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_phong_lobe_marginals_and_mean
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
    section: "Change of variables: how a warp is proved right"
  - id: ii-7-cosine
    page: 80
    source: gem
    claim: Directions with a cosine distribution are the Phong density with n = 1.
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_phong_lobe_marginals_and_mean
      - tests/numerical/test_warp.py::test_cosine_integral_over_the_hemisphere_is_pi_and_the_book_recipe_covers_pi_steradians
    section: Testing the warps statistically
  - id: ii-7-hemisphere
    page: 80
    source: gem
    claim: Points on the unit hemisphere are the sector of the sphere with theta1 = 0, theta2 = pi/2, phi1 = 0, phi2 = pi.
    status: corrected
    correction: That sector has solid angle π, a quarter of the sphere (only y ≥ 0); the hemisphere needs $\phi_2 = 2\pi$ (density $1/(2\pi)$). The printed recipe fails the χ² test and its Monte Carlo estimate of $\int\cos\theta\,d\omega = \pi$ comes out π/2.
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_uniform_hemisphere_passes_and_the_printed_phi2_fails
      - tests/numerical/test_warp.py::test_cosine_integral_over_the_hemisphere_is_pi_and_the_book_recipe_covers_pi_steradians
    section: Errata
  - id: ii-7-tent
    page: 81
    source: gem
    claim: "Separated triangle filter, density printed (1 - x)(1 - y): x = -1 + sqrt(2u) if u < 1/2, 1 - sqrt(2(1 - u)) otherwise, the same for y with v."
    status: corrected
    correction: The warp is right for the density $(1 - |x|)(1 - |y|)$ on $[-1, 1]^2$; the absolute values (and the Domain column) are lost in our copy. The warp's samples are rejected against the unbarred ramp $(1 - x)/2$.
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_tent_passes_and_uniform_and_the_unbarred_formula_fail
      - tests/numerical/test_warp.py::test_tent_matches_scipy_triang
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
    section: Errata
  - id: ii-7-triangle
    page: 81
    source: gem
    claim: "Triangle a0 a1 a2, density 1/area: s = 1 - sqrt(1 - u), t = (1 - s)v, a = a0 + s(a1 - a0) + t(a2 - a0), s in [0, 1], t in [0, 1 - s]."
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_triangle_uniform_inside_and_the_sqrt_free_variant_fails
    section: The gem's claims, checked
  - id: ii-7-sphere
    page: 81
    source: gem
    claim: "Surface of the unit sphere, density 1/(4 pi): theta = arccos(1 - 2u), phi = 2 pi v."
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_sphere_and_sector
    section: Table 1, derived
  - id: ii-7-sphere-sector
    page: 81
    source: gem
    claim: "Sector of the sphere, density 1/((phi2 - phi1)(cos theta1 - cos theta2)): theta = arccos(cos theta1 + u(cos theta2 - cos theta1)), phi = phi1 + v(phi2 - phi1)."
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_sphere_and_sector
    section: Table 1, derived
  - id: ii-7-ball
    page: 81
    source: gem
    claim: "Interior of the sphere of radius R, density 3/(4 pi R^3): theta = arccos(1 - 2u), phi = 2 pi v, r = w^(1/3) R."
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_table1_densities_integrate_to_one_by_quadrature
      - tests/numerical/test_warp.py::test_change_of_variables_by_jacfwd
      - tests/numerical/test_warp.py::test_ball_joint_law_and_the_cube_root_matters
    section: Table 1, derived
  - id: ii-7-frame
    page: 83
    source: gem
    claim: With w = psi/|psi|, t = w with its smallest-magnitude component set to 1, u = t x w/|t x w| and v = w x u form an orthonormal basis (u = v x w, v = w x u, w = u x v), and R = [u v w] turns directions about z to directions about psi.
    status: confirmed
    tests:
      - tests/numerical/test_warp.py::test_frame_orthonormal_right_handed_and_never_degenerate
      - tests/numerical/test_warp.py::test_to_world_turns_the_lobe_about_psi
      - tests/numerical/test_warp.py::test_frame_of_a_huge_or_tiny_float32_vector
    section: Directions about an arbitrary axis
  - id: ii-7-misprints
    page: "81-83"
    source: gem
    claim: Eq. (2) reads alpha_i = F^-1(x_i); the ball's domain reads R in [0, R]; the frame is built "with respect to some unit vector y".
    status: corrected
    correction: Read $\alpha_i = F^{-1}(\xi_i)$, $r \in [0, R]$, and the unit vector ψ. Probably damage in the text we work from.
    tests:
      - tests/numerical/test_warp.py::test_ball_joint_law_and_the_cube_root_matters
      - tests/numerical/test_warp.py::test_frame_orthonormal_right_handed_and_never_degenerate
    section: Errata
  - id: ii-7-rejection
    page: 83
    source: gem
    claim: Some sampling spaces (e.g. the surface of a dodecahedron) are not naturally dealt with by these methods; special-purpose or, as a last resort, rejection techniques are then called for.
    status: not-checkable
    why: A judgement of convenience, not a checkable statement. (A dodecahedron's surface can in fact be sampled without rejection by choosing a face, then one of its triangles, by area, and warping into it.)
