chapter: III.4
title: Fast random rotation matrices
pages: "117-120"
tests:
  - tests/transform/test_random_rotation.py
benchmarks: [bench_random_rotation]
claims:
  - id: iii-4-uniform
    page: "117-118"
    source: gem
    claim: With x uniform in the unit cube, M = -HR (a turn about the pole, then the Householder reflection that moves the pole, times -1) is uniformly distributed in SO(3).
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_arvo_jacobian_volume_is_constant
      - tests/transform/test_random_rotation.py::test_good_samplers_pass_the_haar_battery
      - tests/transform/test_random_rotation.py::test_good_samplers_agree_with_scipy_rotation_random
    section: Measure preservation, as a computation
  - id: iii-4-householder-pole
    page: 118
    source: gem
    claim: Eqs. (4)-(5), the reflection H = I - 2vv^T sends the pole to p = (-2 cos(2 pi x2) sqrt(x3(1 - x3)), -2 sin(2 pi x2) sqrt(x3(1 - x3)), 2 x3 - 1).
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_arvo_matrix_is_the_product_of_eqs_1_to_4
    section: The maths
  - id: iii-4-pole-height
    page: 118
    source: gem
    claim: The third component of p is uniformly distributed over [-1, 1], so the pole goes to a uniform point of the sphere (uniform height and azimuth).
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_arvo_pole_z_and_azimuth_are_uniform
      - tests/transform/test_random_rotation.py::test_pole_image_of_arvo_matrix
    section: The gem's claims, checked
  - id: iii-4-pole-azimuth
    page: 119
    source: gem
    claim: The azimuth angle of p is 2 pi x2.
    status: corrected
    correction: The minus signs of Eq. (5) make the azimuth of $p = He_z$ equal to $2\pi x_2 + \pi$; it is the pole's image under $M$, $Me_z = -p$, whose azimuth is $2\pi x_2$. Uniformity is unaffected.
    tests:
      - tests/transform/test_random_rotation.py::test_pole_image_of_arvo_matrix
    section: The gem's claims, checked
  - id: iii-4-printed-v
    page: 118
    source: gem
    claim: Eq. (4) and the pseudocode of Figure 1 give v and the header random_rotation(x_1, x_2, x_2, M).
    status: corrected
    correction: The text we work from prints $v$ as a broken two-column matrix and the pseudocode's $V$ without its third component $\sqrt{1 - x_3}$; the header must read `random_rotation(x_1, x_2, x_3, M)`. The map is checked against the corrected Eqs. (1)-(4).
    tests:
      - tests/transform/test_random_rotation.py::test_arvo_matrix_is_the_product_of_eqs_1_to_4
    section: The maths
  - id: iii-4-r-sign
    page: 117
    source: gem
    claim: Eq. (1), R is the rotation by 2 pi x1 about the z axis.
    status: corrected
    correction: Printed as it is, $R$ turns by $+2\pi x_1$ for row vectors and by $-2\pi x_1$ for column vectors, as used here (the quaternion of $M$ has the half angle $\psi = -\pi x_1$). Harmless, since $x_1 \mapsto 1 - x_1$ preserves the uniform distribution; we keep $R$ as printed so that the C code's golden value is reproduced.
    tests:
      - tests/transform/test_random_rotation.py::test_arvo_map_is_the_subgroup_map_of_a_quaternion
    section: Arvo's map is Shoemake's subgroup map
  - id: iii-4-three-uniforms
    page: 119
    source: gem
    claim: The method requires three uniformly distributed random numbers.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_samplers_are_the_maps_of_uniform_cube
      - tests/transform/test_random_rotation.py::test_uniform_cube_is_uniform_and_independent
    section: The code
  - id: iii-4-jitter
    page: 119
    source: gem
    claim: Stratified or jittered inputs give rotations that inherit the benefits, namely less clumping.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_jittering_reduces_variance
      - tests/transform/test_random_rotation.py::test_jittered_cube_is_stratified
    section: The gem's claims, checked
  - id: iii-4-restricted-inputs
    page: "119-120"
    source: gem
    claim: Restricting the ranges of the inputs (keeping them uniform) gives uniformly distributed perturbations ("wobbles") within given limits.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_wobble_is_haar_restricted_to_the_box
    section: The gem's claims, checked
  - id: iii-4-wobble-recipe
    page: 120
    source: gem
    claim: Figure 2b, restricting x1 and x3 to [0, 0.1] gives small perturbations of the arrow at the pole (a wobble).
    status: refuted
    correction: That box is centred on $M(0, x_2, 0) = \operatorname{diag}(-1, -1, 1)$, a half turn about $z$; with $d = 0.1$ every rotation turns by 144°–180°, although the pole moves by at most 36.9°, which is why the arrows look like a wobble. Centre $x_1$ on $\tfrac12$ ($x_1 \in [\tfrac12 - \tfrac d2, \tfrac12 + \tfrac d2]$, $x_3 \in [0, d]$) for rotations of at most about 41°; `rr.wobble(..., centred=True)` is the fix, `centred=False` the book's recipe. The box gives Haar measure restricted to its image, not a uniform distribution on a ball of rotations (exercise).
    tests:
      - tests/transform/test_random_rotation.py::test_book_wobble_is_a_perturbation_of_a_half_turn
      - tests/transform/test_random_rotation.py::test_centred_wobble_is_small
    section: The gem's claims, checked
  - id: iii-4-code-wobble-comment
    page: 120
    source: code
    claim: The comment of rand_rotation.c suggests x[0] in [0, d] (with x[2] small) for small perturbations.
    status: refuted
    correction: The same flaw as Figure 2b; the perturbations are centred on the half turn about $z$. Use $x_1$ around $\tfrac12$.
    tests:
      - tests/transform/test_random_rotation.py::test_book_wobble_is_a_perturbation_of_a_half_turn
    section: The gem's claims, checked
  - id: iii-4-code-golden
    page: 120
    source: code
    claim: rand_rotation({0.1, 0.2, 0.3}) prints a rotation matrix (det 1.000000) built with V of length sqrt 2, M = (VV^T - I)R, and 2 pi as PITIMES2 = 6.283185.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_golden_value_of_rand_rotation_c
    section: The code
  - id: iii-4-errata-sincos
    page: 464
    source: errata
    claim: "Official errata (p. 464): the article uses cos and sin for computing Vx and Vy, the code uses sin and cos."
    status: confirmed
    correction: Reproduced. The swap is harmless, being the same map at $x_2 \mapsto \tfrac14 - x_2$; the C code's golden value is our $M(0.1, 0.05, 0.3)$.
    tests:
      - tests/transform/test_random_rotation.py::test_golden_value_of_rand_rotation_c
    section: The code
  - id: iii-4-faster
    page: 117
    source: gem
    claim: The method is slightly faster than the previous one (Arvo 1991, Graphics Gems II).
    status: not-checkable
    why: The earlier code is not in the book. The chapter instead times the routes to a random matrix (the direct map, the subgroup quaternion, a naive transcription, scipy) against the cost of writing the output.
