chapter: II.3
title: The rolling ball
pages: "51-60"
tests:
  - tests/numerical/test_rollingball.py
benchmarks: [bench_rollingball]
claims:
  - id: ii-3-axis-eq1
    page: 53
    source: gem
    claim: "Eq. (1): a mouse increment (dx, dy) turns the object about the unit axis n = (-dy, dx, 0)/dr, in the screen plane and perpendicular to the motion; moving left/right turns about the vertical screen axis, forward/back about the horizontal one."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_axis_lies_in_the_screen_plane_perpendicular_to_the_motion
    section: The maths
  - id: ii-3-angle-eq2
    page: 53
    source: gem
    claim: "Eq. (2): the angle theta = arctan(dr/R) is approximately dr/R, with cos theta = R/sqrt(R^2 + dr^2) and sin theta = dr/sqrt(R^2 + dr^2)."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_gem_angle_eq2_needs_no_trigonometry
    section: The maths
  - id: ii-3-radius-100
    page: 53
    source: gem
    claim: For mouse increments of a few pixels a ball radius R of about 100 is appropriate.
    status: not-checkable
    why: A judgement of how the control feels to a user; no computation can confirm it.
    section: The idea
  - id: ii-3-eq3-rodrigues
    page: "53-54"
    source: gem
    claim: "Eq. (3) is the matrix of the rotation by theta about the unit axis n (for column vectors)."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_matrix_is_the_rotation_of_eqs_1_to_3
      - tests/numerical/test_rollingball.py::test_commutator_signs_matrices_versus_differential_operators
    section: The code
  - id: ii-3-eq4-entry
    page: 54
    source: gem
    claim: "Eq. (4), Eq. (3) with Eq. (1) substituted, has the middle entry cos theta + (dy/dr)^2 (1 - cos theta)."
    status: corrected
    correction: "The middle entry is $\\cos\\theta + (dx/dr)^2(1 - \\cos\\theta)$; as printed the matrix is not orthogonal. The other eight entries are right. Not in the official errata (possibly damage in the text we work from)."
    tests:
      - tests/numerical/test_rollingball.py::test_printed_eq4_has_a_wrong_entry_and_the_corrected_one_is_ours
    section: Errata
  - id: ii-3-single-step
    page: 54
    source: gem
    claim: Applying the increment as an x rotation followed by a y rotation instead of one rotation about n gives a different result, although the difference may be nearly unobservable.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_single_step_versus_x_then_y_differs_at_second_order
    section: The gem's claims, checked
  - id: ii-3-context-free
    page: "51, 53"
    source: gem
    claim: The method is context-free; only the difference between successive mouse positions matters, so the cursor can be hidden and warped.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_context_free_only_increments_matter
    section: The code
  - id: ii-3-counter-rotation
    page: "51-53"
    source: gem
    claim: Small counter-clockwise circles of the mouse turn the object clockwise about the screen perpendicular, and clockwise circles counter-clockwise; larger circles turn it more.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_small_circles_counter_rotate_by_minus_area_over_r2
    section: The holonomy, measured
  - id: ii-3-holonomy-area
    page: "51-55"
    source: gem
    claim: "(Quantified here, not in the gem.) A small closed loop enclosing the signed area A turns the ball by -A/R^2 about the view axis, with relative error O(rho^2/R^2) and an axis tilt O(rho^3/R^3); for R = 100 a circle of radius 5 gives -0.00784 and of radius 10 gives -0.0312."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_small_circles_counter_rotate_by_minus_area_over_r2
    section: The maths
  - id: ii-3-large-twist
    page: 53
    source: gem
    claim: A large rotation about the screen perpendicular is made by rolling the object 90 degrees, turning it about the former screen perpendicular, and rolling back.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_large_rotation_about_the_view_axis_by_rolling_90_degrees
    section: The gem's claims, checked
  - id: ii-3-viewpoint
    page: 55
    source: gem
    claim: Changing the sign of n rotates the viewpoint instead of the object; small clockwise hand motions then turn the viewpoint clockwise while the object is still seen to turn counter-clockwise.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_viewpoint_sign_flip_is_the_inverse_seen_from_the_camera
    section: The gem's claims, checked
  - id: ii-3-commutators
    page: 55
    source: gem
    claim: "Eqs. (5)-(7): the right-handed generators satisfy [L_y, L_z] = -L_x and cyclic, whether represented as matrices or as differential operators L_x = y d/dz - z d/dy."
    status: corrected
    correction: "The minus signs hold for the differential operators; the right-handed rotation *matrices* satisfy $[K_x, K_y] = +K_z$ (an operator bracket is the matrix bracket reversed). The counter-rotation follows in either representation."
    tests:
      - tests/numerical/test_rollingball.py::test_commutator_signs_matrices_versus_differential_operators
    section: Errata
  - id: ii-3-su2-eq8
    page: 56
    source: gem
    claim: "Eq. (8): U = I cos(theta/2) - i n.sigma sin(theta/2) is the SU(2) form of the rolling ball, equivalent to the quaternion (cos(theta/2), n sin(theta/2)), and it yields the ordinary rotation matrix."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_quaternion_and_su2_match_the_matrix_and_scipy
    section: The gem's claims, checked
  - id: ii-3-o4-eq11
    page: "57-58"
    source: gem
    claim: "Eq. (11): R = I_4 cos theta + (n.L) sin theta with the printed 4x4 matrices n.L+ and n.L- is a rotation of 4-space, and the two rolling balls are independent (they commute)."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_o4_rolling_balls_are_rotations_that_commute
    section: The gem's claims, checked
  - id: ii-3-o4-all-dof
    page: 58
    source: gem
    claim: Two copies of the rolling ball, one for L+ and one for L-, manipulate all six degrees of freedom of four-dimensional orientation.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_o4_printed_matrices_eq9_normalisation_and_eq10
    section: The gem's claims, checked
  - id: ii-3-eq10
    page: 57
    source: gem
    claim: "Eq. (10): [L_i^+-, L_j^+-] = -eps_ijk L_k^+- and, as printed, [L_i^+-, L_j^+-] = 0."
    status: corrected
    correction: "The second relation must read $[L^+_i, L^-_j] = 0$; the first holds for differential operators (with a plus sign for matrices)."
    tests:
      - tests/numerical/test_rollingball.py::test_o4_printed_matrices_eq9_normalisation_and_eq10
    section: Errata
  - id: ii-3-o4-normalisation
    page: "57-58"
    source: gem
    claim: The printed 4x4 matrix n.L+- is the combination L+- of Eq. (9) contracted with n.
    status: corrected
    correction: "It is twice Eq. (9)'s normalisation (needed so that $(\\vec n\\cdot\\vec L^\\pm)^2 = -I$); with the operator convention $L_{\\mu\\nu} = x_\\mu\\partial_\\nu - x_\\nu\\partial_\\mu$ the printed $\\vec n\\cdot\\vec L^\\pm$ equals $2\\,\\vec n\\cdot\\vec L^\\mp$."
    tests:
      - tests/numerical/test_rollingball.py::test_o4_printed_matrices_eq9_normalisation_and_eq10
    section: Errata
  - id: ii-3-boost-eq12
    page: 58
    source: gem
    claim: "Eq. (12), the boost with velocity v-hat tanh(xi), driven by the mouse through Eq. (13) and xi = artanh(dr/s), preserves diag(1, 1, -1)."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_boost_eq12_preserves_the_form_and_is_an_exponential
    section: The gem's claims, checked
  - id: ii-3-lorentz-commutators
    page: 59
    source: gem
    claim: "[L, B_x] = -B_y, [L, B_y] = +B_x and [B_x, B_y] = +L, the opposite sign to the analogous O(3) relation."
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_lorentz_commutators_as_printed_for_operators
    section: The gem's claims, checked
  - id: ii-3-thomas
    page: 59
    source: gem
    claim: Small clockwise mouse circles of the Lorentz rolling ball rotate the spatial frame clockwise, the opposite of the O(3) rolling ball (Thomas precession).
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_thomas_precession_of_small_mouse_circles
      - tests/numerical/test_rollingball.py::test_wigner_angle_of_two_boosts_matches_the_closed_form
    section: The gem's claims, checked
  - id: ii-3-o31-complex
    page: 58
    source: gem
    claim: The O(3,1) analogue of the O(4) splitting requires complex combinations of the generators.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_o4_rolling_balls_are_rotations_that_commute
    section: The maths
  - id: ii-3-code-axis
    page: 53
    source: code
    claim: 3d.c computes the axis as (+dy, dx, 0)/dr, for window systems with a left-handed screen.
    status: confirmed
    tests:
      - tests/numerical/test_rollingball.py::test_c_model_axis_is_eq1_with_y_down_and_nan_at_zero_motion
    section: Errata
  - id: ii-3-code-zero-motion
    page: 53
    source: code
    claim: "3d.c's ModifyObject computes a rotation for every mouse event, including one without motion (dx = dy = 0, e.g. a button press)."
    status: refuted
    correction: "It divides by $dr$ without a guard: an event with no motion gives 0/0 = NaN in the axis, the matrix and from then on the object's frame. The module's formulas never divide by $dr$ and give the identity, with finite gradients."
    tests:
      - tests/numerical/test_rollingball.py::test_c_model_axis_is_eq1_with_y_down_and_nan_at_zero_motion
      - tests/numerical/test_rollingball.py::test_zero_motion_is_the_identity_with_finite_gradients
    section: Errata
  - id: ii-3-code-stubs
    page: 53
    source: code
    claim: 3d.c is a complete implementation of the method.
    status: not-checkable
    why: "According to the design notes its matrix routines (Make3DRot, Make3DTranslation, CombineMatrices3D) are empty stubs; the C code is not part of this repository, so this book cannot run it."
    section: Errata
