chapter: III.8
title: Physically based superquadrics
pages: "137-159"
tests:
  - tests/transform/test_superquadric.py
  - tests/transform/test_rigid_body.py
  - tests/transform/test_superquadric_fit.py
benchmarks: [bench_superquadric]
extra_pages: [superquadric_fitting]  # the lecture page on fitting range data
claims:
  - id: iii-8-surfaces
    page: 147-148
    source: gem
    claim: 'The parametric ellipsoid and toroid (signed powers of cos and sin) lie on the zero sets of the inside-outside functions.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_ellipsoid_surface_is_the_zero_set
      - tests/transform/test_superquadric.py::test_toroid_surface_is_the_zero_set
    section: Superquadric geometry (Appendix A)
  - id: iii-8-normal
    page: 148
    source: gem
    claim: 'One parametric normal formula, N = (c(v,2-n) c(u,2-e)/a1, c(v,2-n) s(u,2-e)/a2, s(v,2-n)/a3), serves ellipsoids and toroids alike (alpha does not appear).'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_normals_parametric_tangent_cross_and_gradient_agree
    section: Superquadric geometry (Appendix A)
  - id: iii-8-symmetry
    page: 139-141
    source: gem
    claim: 'For constant density the centre of mass is the origin and the products of inertia vanish by symmetry.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_structure_symmetry_and_triangle_inequality
      - tests/transform/test_superquadric.py::test_rotated_body_monte_carlo_matches_world_tensor
    section: "The maths: mass properties from beta functions"
  - id: iii-8-jacobians
    page: 156-158
    source: gem
    claim: 'The Jacobian determinants of the ellipsoid''s shells and of the toroid''s outer and inner shells are single products of powers.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_ellipsoid_against_cartesian_quadrature
      - tests/transform/test_superquadric.py::test_toroid_against_cartesian_quadrature
    section: "The maths: mass properties from beta functions"
  - id: iii-8-volume
    page: 141
    source: gem
    claim: 'V_E = (2/3) a1 a2 a3 e n B(e/2, e/2) B(n, n/2) and V_T = 2 a1 a2 a3 alpha e n B(e/2, e/2) B(n/2, n/2).'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_ellipsoid_against_cartesian_quadrature
      - tests/transform/test_superquadric.py::test_toroid_against_cartesian_quadrature
      - tests/transform/test_superquadric.py::test_monte_carlo_agrees_within_standard_errors
    section: Two independent references
  - id: iii-8-inertia
    page: 141-142
    source: gem
    claim: 'The body-frame inertia tensors are rho diag(i2+i3, i1+i3, i1+i2) with the second moments i1, i2, i3 of the ellipsoid and the toroid in beta functions.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_ellipsoid_against_cartesian_quadrature
      - tests/transform/test_superquadric.py::test_toroid_against_cartesian_quadrature
      - tests/transform/test_superquadric.py::test_monte_carlo_agrees_within_standard_errors
      - tests/transform/test_superquadric.py::test_textbook_bodies
    section: Two independent references
  - id: iii-8-tables
    page: 143-145
    source: gem
    claim: 'The twelve tabulated shapes (block, cylinder, pillow, ellipsoid, pyramids, cones; five toroids) have the printed volumes and moments I/rho.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_ellipsoid_table_row
      - tests/transform/test_superquadric.py::test_toroid_table_row
      - tests/transform/test_superquadric.py::test_table_check_rejects_plausible_slips
    section: The tables of special shapes (pp. 143–145)
  - id: iii-8-radii
    page: 143
    source: gem
    claim: 'a1, a2, a3 are the principal radii, not the diameters.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_table_check_rejects_plausible_slips
    section: The tables of special shapes (pp. 143–145)
  - id: iii-8-table-limits
    page: 143-145
    source: gem
    claim: 'The table rows with an exponent 0 (block, cylinder, pillow, rectangular toroid, ...) are values of the general formulas.'
    status: corrected
    correction: 'They are limits; evaluated directly the formulas read $0 \cdot \infty$. $x\,\mathrm B(px, qx) = \frac{p+q}{pq}\frac{\Gamma(1+px)\Gamma(1+qx)}{\Gamma(1+(p+q)x)}$ is analytic at $x = 0$ and gives them, with correct gradients.'
    tests:
      - tests/transform/test_superquadric.py::test_ellipsoid_table_row
      - tests/transform/test_superquadric.py::test_gradient_at_the_limits_is_the_one_sided_derivative
    section: "The maths: mass properties from beta functions"
  - id: iii-8-alpha
    page: 138
    source: gem
    claim: 'The hole parameter alpha should exceed 1 to avoid self-intersection; the toroid formulas describe the solid for alpha >= 1.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_alpha_one_is_allowed_for_moments_only
      - tests/transform/test_superquadric.py::test_sqfinal_golden_values
    section: "`sqfinal.c`'s own output"
  - id: iii-8-gamma-cf
    page: 152
    source: gem
    claim: 'ln Gamma by a continued fraction (Abramowitz and Stegun 6.1.48) at x + 5, shifted down, is accurate for the beta functions.'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_gamma_continued_fraction
    section: "Appendix C: a continued fraction for Γ"
  - id: iii-8-gamma-paren
    page: 152
    source: gem
    claim: "The printed G(x) of Appendix C, with its parentheses as printed."
    status: corrected
    correction: 'One surplus ")" (a typo); the continued fraction itself is right.'
    tests:
      - tests/transform/test_superquadric.py::test_gamma_continued_fraction
    section: "Appendix C: a continued fraction for Γ"
  - id: iii-8-abramowitz
    page: 152
    source: gem
    claim: 'The continued fraction''s source is cited as "Abremowitz" and Stegun (also in sqfinal.c).'
    status: corrected
    correction: 'Abramowitz (a spelling slip); the coefficients are those of Abramowitz and Stegun 6.1.48.'
    tests:
      - tests/transform/test_superquadric.py::test_gamma_continued_fraction
    section: "Appendix C: a continued fraction for Γ"
  - id: iii-8-beta-positive
    page: 151
    source: gem
    claim: 'The arguments m, n of the beta function are "nonnegative".'
    status: corrected
    correction: 'They must be positive; $\mathrm B(0, y)$ diverges, which is why the limits $e, n \to 0$ need the $x\,\mathrm B(px, qx)$ form.'
    tests:
      - tests/transform/test_superquadric.py::test_beta_arguments_must_be_positive_and_the_limits_need_xbeta
    section: Appendix D's bookkeeping
  - id: iii-8-rotation-matrix
    page: 150
    source: gem
    claim: 'Appendix B''s rotation matrix of the unit quaternion, with R13 = 2 q1 q3 + 2 q2 q3 and R31 = 2 q1 q3 - 2 q0 q1.'
    status: corrected
    correction: '$R_{13} = 2\hat q_1\hat q_3 + 2\hat q_0\hat q_2$ and $R_{31} = 2\hat q_1\hat q_3 - 2\hat q_0\hat q_2$; as printed $R^{\mathsf T}R \ne 1$ and $\det R \ne 1$.'
    tests:
      - tests/transform/test_superquadric.py::test_printed_appendix_b_matrix_is_not_a_rotation_and_the_corrected_one_is
    section: "Appendix B: the rotation matrix, and the world-frame tensor"
  - id: iii-8-world-tensor
    page: 146
    source: gem
    claim: "The world-frame tensor is the double sum over k and j of R_ik R_jj (I_body)_kj."
    status: corrected
    correction: '$(I^{\text{world}})_{ij} = \sum_{k,l} R_{ik} R_{jl} (I^{\text{body}})_{kl}$, i.e. $R\,I\,R^{\mathsf T}$; the printed sum (index $j$ used twice) changes the eigenvalues, which a rotation cannot.'
    tests:
      - tests/transform/test_superquadric.py::test_world_tensor_invariants_and_the_printed_index_typo
      - tests/transform/test_superquadric.py::test_rotated_body_monte_carlo_matches_world_tensor
      - tests/transform/test_rigid_body.py::test_inertia_world_refuses_a_matrix_that_is_not_a_rotation
    section: "Appendix B: the rotation matrix, and the world-frame tensor"
  - id: iii-8-world-inverse
    page: 146
    source: gem
    claim: 'The inverse world tensor is R (I_body)^-1 R^T, so only the constant body tensor is ever inverted.'
    status: confirmed
    tests:
      - tests/transform/test_rigid_body.py::test_inertia_world_is_R_I_Rt_and_its_inverse
    section: "Appendix B: the rotation matrix, and the world-frame tensor"
  - id: iii-8-rigid-body
    page: 149-150
    source: gem
    claim: "The state (x, q, P, L) with q' = (1/2)(0, omega) q, omega = (I_world)^-1 L, moves the rigid body."
    status: confirmed
    tests:
      - tests/transform/test_rigid_body.py::test_q_derivative_is_barr_formula_and_gives_R_dot_equal_omega_cross_R
      - tests/transform/test_rigid_body.py::test_rk4_agrees_with_scipy_dop853_on_a_torqued_body
      - tests/transform/test_rigid_body.py::test_intermediate_axis_flips_and_the_others_are_stable
    section: A tumbling superquadric
  - id: iii-8-density-twice
    page: 141, 154
    source: gem
    claim: 'Appendix D defines (rho V, i1, i2, i3) with the density inside the i''s, and the main text multiplies the i''s by rho again.'
    status: corrected
    correction: 'The $i$''s are purely geometric and $\mathbf I = \rho\,\operatorname{diag}(i_2 + i_3, \dots)$, as in the main text and the tables ("$I_{11}/\rho$"); used together, $\rho$ appears twice.'
    tests:
      - tests/transform/test_superquadric.py::test_density_scales_the_tensor
    section: Appendix D's bookkeeping
  - id: iii-8-seven-quantities
    page: 154
    source: gem
    claim: 'A density rho(r, u, v) would need "seven quantities instead of four" (six entries of the tensor and the mass).'
    status: refuted
    correction: 'Ten. The centre of mass leaves the origin, so its three first moments $\int \rho\,\mathbf x\,dV$ are needed too, to place the body and to move the tensor to the centre of mass: $1 + 3 + 6 = 10$ integrals.'
    tests:
      - tests/transform/test_superquadric.py::test_varying_density_needs_ten_integrals_and_eight_separate_octants
    section: Appendix D's bookkeeping
  - id: iii-8-eight-pieces
    page: 154-155
    source: gem
    claim: 'With a variable density "the eight different pieces would need to be computed separately".'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_varying_density_needs_ten_integrals_and_eight_separate_octants
    section: Appendix D's bookkeeping
  - id: iii-8-appd-integrand
    page: 156
    source: gem
    claim: 'The fourth row of Appendix D''s expanded integrand (for z^2) carries sin(v)^(n-1).'
    status: corrected
    correction: '$\sin(v)^{3n-1}$, as the next line (after the $u$ integral) has it; with $n - 1$ the $z^2$ moment would be wrong.'
    tests:
      - tests/transform/test_superquadric.py::test_ellipsoid_against_cartesian_quadrature
    section: "The maths: mass properties from beta functions"
  - id: iii-8-appd-dr
    page: 158
    source: gem
    claim: 'The toroid''s integral is written without its dr.'
    status: corrected
    correction: 'The integral is over $du\,dv\,dr$ (a typo; the results are right).'
    tests:
      - tests/transform/test_superquadric.py::test_toroid_against_cartesian_quadrature
    section: "The maths: mass properties from beta functions"
  - id: iii-8-sqfinal-golden
    page: 474-477
    source: code
    claim: "sqfinal.c's main prints Gamma and beta values, V_E/pi = 4/3, V_T/pi^2 = 2 and the two body tensors at unit parameters."
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_sqfinal_golden_values
    section: "`sqfinal.c`'s own output"
  - id: iii-8-sqfinal-posn
    page: 476-477
    source: code
    claim: "sqfinal.c's sqellipsoidposn and sqtoroidposn compute points on the ellipsoid and the toroid."
    status: refuted
    correction: 'They do not. Both set `sv = cos(v)` where $\sin v$ is meant; the two bodies are swapped (the "ellipsoid" routine uses $\alpha$, the "toroid" one has no $\alpha$); `pow()` of the signed cosine and sine gives NaN outside the first octant. Use the formulas of Appendix A (`sq.ellipsoid_surface`, `sq.toroid_surface`).'
    tests:
      - tests/transform/test_superquadric.py::test_sqfinal_position_routines_as_printed_are_wrong
    section: Errata
  - id: iii-8-sqfinal-sgn
    page: 476
    source: code
    claim: "sqfinal.c's sgn(0) returns -1 (\"for speed\"), where the text defines sgn(0) = 0."
    status: not-checkable
    why: 'A convention that matters only on the coordinate planes, a set of measure zero; the module follows the text''s sgn(0) = 0.'
  - id: iii-8-errata-unused-474
    page: 474
    source: errata
    claim: "sqfinal.c declares rho, iworld and R without using them (official errata, p. 474)."
    status: not-checkable
    why: 'Unused declarations in the printed listing; nothing is computed from them (the code distribution no longer has them).'
  - id: iii-8-errata-main-477
    page: 477
    source: errata
    claim: 'main must call sq_ellipsoid_tensor with five "1."''s and sq_toroid_tensor with six "1."''s (official errata, p. 477).'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_sqfinal_golden_values
    section: "`sqfinal.c`'s own output"
  - id: iii-8-errata-unused-x-477
    page: 477
    source: errata
    claim: "sqfinal.c declares an unused x (official errata, p. 477)."
    status: not-checkable
    why: 'An unused declaration; nothing is computed from it.'
  - id: iii-8-errata-posn-476
    page: 476-477
    source: errata
    claim: 'The position routines are "not particularly useful in their current forms; they do not return any values" (official errata, pp. 476-477).'
    status: confirmed
    tests:
      - tests/transform/test_superquadric.py::test_sqfinal_position_routines_as_printed_are_wrong
    section: Errata
