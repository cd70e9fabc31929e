chapter: III.6
title: Uniform random rotations
pages: "124-132"
tests:
  - tests/test_stats.py
  - tests/transform/test_random_rotation.py
benchmarks: []
claims:
  - id: iii-6-haar-criterion
    page: 124
    source: gem
    claim: A random rotation X is uniform when RX and XR have the distribution of X for every fixed rotation R (the Haar criterion); it detects lumps in a distribution.
    status: confirmed
    tests:
      - tests/test_stats.py::test_battery_rejects_each_wrong_sampler_and_its_blind_spots_are_real
      - tests/test_stats.py::test_invariance_test_is_blind_to_a_symmetry_of_the_bias
    section: The idea
  - id: iii-6-arvo-1991
    page: 124
    source: gem
    claim: A uniformly distributed axis with a uniformly distributed angle (Arvo 1991) does not give uniformly distributed rotations.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_mean_abs_w_is_4_over_3pi_and_uniform_angle_gives_2_over_pi
      - tests/test_stats.py::test_battery_rejects_each_wrong_sampler_and_its_blind_spots_are_real
    section: The gem's claims, checked
  - id: iii-6-planar
    page: 125
    source: gem
    claim: For a uniform planar angle the mean of |x| is 2/pi (about 0.6366); choosing x uniform on [-1, 1] with y = ±sqrt(1 - x^2) gives 1/2, so it is not uniform.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_planar_warm_up_means
    section: A warm-up in the plane
  - id: iii-6-sphere-coordinate
    page: 126
    source: gem
    claim: Each coordinate of a point uniformly distributed on the sphere is uniformly distributed (mean magnitude 1/2), though not independently.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_arvo_pole_z_and_azimuth_are_uniform
      - tests/test_stats.py::test_battery_result_structure
    section: Uniform points on spheres
  - id: iii-6-integral-signs
    page: "126-127, 131"
    source: gem
    claim: The sphere integrals and the hypersphere distribution are printed with integrands -2 pi cos(t) sin(t), -2 pi cos(t) and -4 pi cos^2(t).
    status: corrected
    correction: Without the minus signs they give the stated values ($\tfrac12$, $x$ and $\tfrac{2}{\pi}(x\sqrt{1-x^2} + \arcsin x)$); with them the results are negative. Probably damage in the text we work from.
    tests:
      - tests/transform/test_random_rotation.py::test_printed_integrals_of_pp_126_to_131
    section: Errata
  - id: iii-6-quaternion-notation
    page: 127
    source: gem
    claim: Unit quaternions are written w + iv + jx + kz, with the rotation matrix printed on p. 127.
    status: corrected
    correction: It should read $w + ix + jy + kz$; the printed matrix is then the rotation matrix of $(w, x, y, z)$ for column vectors.
    tests:
      - tests/transform/test_random_rotation.py::test_printed_quaternion_matrix_of_p127
    section: Errata
  - id: iii-6-truncated-sentence
    page: 127
    source: gem
    claim: '"So only uniformly distributed unit quaternions."'
    status: corrected
    correction: The sentence is truncated; it must end "…give uniformly distributed rotations". The battery gives the same results on a sample as quaternions and as matrices.
    tests:
      - tests/test_stats.py::test_quaternions_and_matrices_give_the_same_results
    section: Uniform points on spheres
  - id: iii-6-mean-abs-w
    page: 128
    source: gem
    claim: The mean magnitude of a component of a uniform unit quaternion is 4/(3 pi), about 0.4244.
    status: confirmed
    tests:
      - tests/test_stats.py::test_abs_component_density_cdf_and_mean
      - tests/transform/test_random_rotation.py::test_mean_abs_w_is_4_over_3pi_and_uniform_angle_gives_2_over_pi
    section: The gem's claims, checked
  - id: iii-6-uniform-angle-factor
    page: 128
    source: gem
    claim: With the angle uniform between 0 and 2 pi the mean magnitude of w is 2/pi, 3/2 times the correct value.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_mean_abs_w_is_4_over_3pi_and_uniform_angle_gives_2_over_pi
    section: The gem's claims, checked
  - id: iii-6-gaussian
    page: 128
    source: gem
    claim: Four independent normal deviates, normalised, give a uniformly distributed unit quaternion.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_good_samplers_pass_the_haar_battery
      - tests/test_stats.py::test_second_level_every_test_is_calibrated_for_every_correct_sampler
    section: Two correct samplers
  - id: iii-6-subgroup
    page: 129
    source: gem
    claim: The subgroup algorithm, q = [s1 r1, c1 r1, s2 r2, c2 r2] with r1 = sqrt(1 - X0), r2 = sqrt(X0), theta_i = 2 pi X_i, gives uniformly distributed rotations from three uniforms.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_subgroup_jacobian_volume_is_constant
      - tests/transform/test_random_rotation.py::test_good_samplers_pass_the_haar_battery
      - tests/test_stats.py::test_second_level_every_test_is_calibrated_for_every_correct_sampler
    section: "Why the map is exactly right: it preserves volume"
  - id: iii-6-generalizes
    page: 129
    source: gem
    claim: The subgroup method generalises efficiently to any number of dimensions, and to groups other than rotations.
    status: not-checkable
    why: A statement about a family of algorithms. The chapter's exercise implements SO(n) by the subgroup algorithm and checks n = 4 and 5, and the S3 example is checked; no unit test can cover "any group".
  - id: iii-6-derivation
    page: 130
    source: gem
    claim: The z placement (w, x, y, 0) sends the pole to height 2w^2 - 1, and its product with the z rotation is [cx + sy, -sx + cy, sw, cw].
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_subgroup_derivation_of_p130
    section: The gem's claims, checked
  - id: iii-6-cosets
    page: 130
    source: gem
    claim: The arrangements of a triangle's vertices with the subgroup {(1,2,3), (3,2,1)} have the cosets {(1,2,3),(3,2,1)}, {(2,3,1),(1,3,2)}, {(3,1,2),(2,1,3)}.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_s3_cosets_of_p130
    section: The gem's claims, checked
  - id: iii-6-component-cdf
    page: 131
    source: gem
    claim: A component such as sqrt(X0) sin(2 pi X2) has mean magnitude 4/(3 pi) and P(|c| <= x) = (2/pi)(x sqrt(1 - x^2) + arcsin x), from the product-distribution integral.
    status: confirmed
    tests:
      - tests/test_stats.py::test_shoemake_product_integral_for_the_component_cdf
      - tests/test_stats.py::test_abs_component_density_cdf_and_mean
    section: The gem's claims, checked
  - id: iii-6-sin-notation
    page: 131
    source: gem
    claim: The distribution of "sin pi/2 X_2" is (2/pi) arcsin x.
    status: corrected
    correction: The expression means $\sin(\tfrac{\pi}{2}X_2)$, whose CDF is $\tfrac{2}{\pi}\arcsin x$.
    tests:
      - tests/transform/test_random_rotation.py::test_printed_integrals_of_pp_126_to_131
    section: Errata
  - id: iii-6-code-urot
    page: 129
    source: code
    claim: urot.c's Qt_Random({0.1, 0.2, 0.3}) is (x, y, z, w) = (0.902251, 0.293159, 0.300750, -0.097720), stored scalar-last, and M3_RandomRot builds its matrix with Qt_ToMatrix.
    status: confirmed
    tests:
      - tests/transform/test_random_rotation.py::test_golden_values_of_urot_c
    section: The code
  - id: iii-6-code-row-vectors
    page: 127
    source: code
    claim: urot.c's Qt_ToMatrix gives the rotation matrix of p. 127.
    status: corrected
    correction: '`Qt_ToMatrix` builds the matrix for row vectors ("vnew = vold mat"), the transpose of the matrix printed on p. 127, which is for column vectors.'
    tests:
      - tests/transform/test_random_rotation.py::test_golden_values_of_urot_c
    section: The code
  - id: iii-6-code-lcg
    page: 129
    source: code
    claim: urot.c's Qt_RandomG makes its uniforms with an inline generator seed = (seed + 1) * 69069 on a signed 32-bit integer.
    status: not-checkable
    why: It relies on signed 32-bit overflow wrapping around, which ISO C leaves undefined (port it with unsigned arithmetic); the behaviour depends on the compiler, and this book runs no C.
  - id: iii-6-see-also
    page: 132
    source: gem
    claim: The "See also G3, C.4" cross-reference at the end of the gem.
    status: not-checkable
    why: III.6 and III.7 cite the same appendix entry, so it cannot be right for both; the appendix is not in the text we work from.
