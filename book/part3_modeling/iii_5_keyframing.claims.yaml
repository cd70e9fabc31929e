chapter: III.5
title: Issues and techniques for keyframing transformations
pages: "121-123"
tests:
  - tests/transform/test_keyframe.py
benchmarks: []
claims:
  - id: iii-5-entrywise-unnatural
    page: 121
    source: gem
    claim: >-
      Simple (linear) interpolation of the unmatrix parameters between samples can give unnatural motion.
      (The gem says nothing about blending matrix entries; the chapter's opening example of that is its own
      motivation.)
    status: confirmed
    tests:
      - tests/transform/test_keyframe.py::test_log_scale_midpoint_claim
      - tests/transform/test_keyframe.py::test_zero_mark_problem_and_the_relative_recipe
    section: The gem's claims, checked
  - id: iii-5-log-scale
    page: 121
    source: gem
    claim: Halfway between scale factors 0.5 and 2.0 a linear blend gives 1.25 where 1.0 is expected; blending the logarithms fixes it.
    status: confirmed
    tests:
      - tests/transform/test_keyframe.py::test_log_scale_midpoint_claim
      - tests/transform/test_keyframe.py::test_scale_midpoint_in_the_interpolator
    section: The gem's claims, checked
  - id: iii-5-shortest-turn
    page: 122
    source: gem
    claim: The shortest path from 10 degrees to 350 degrees is -20 degrees, not +340 degrees.
    status: confirmed
    tests:
      - tests/transform/test_keyframe.py::test_shortest_angle_claim
    section: The gem's claims, checked
  - id: iii-5-zero-mark
    page: 122
    source: gem
    claim: Interpolating relative to the first sample solves the zero-mark problem, because the rotation angles of the identity are all zero.
    status: corrected
    correction: >-
      Only while the relative turn is below 180°. And the zero mark of angles that come out of a decomposition
      is not at 0°: unmatrix computes them with atan2, in $(-180°, 180°]$, so the long way round appears at
      $\pm 180°$ (keys at 170° and 190° blend through 0°, a turn of $-340°$). The relative recipe and slerp
      take the short way in both cases.
    tests:
      - tests/transform/test_keyframe.py::test_zero_mark_problem_and_the_relative_recipe
    section: The gem's claims, checked
  - id: iii-5-axis-problem
    page: 122
    source: gem
    claim: Interpolating relative to the segment's first sample solves the axis problem (an object turning about its own axis).
    status: corrected
    correction: >-
      Exactly only when the relative rotation is about a coordinate axis of the first key. About a general
      axis the Euler-angle blend of $D = M_i^{-1} M_{i+1}$ leaves the axis, by an amount that grows like
      $\theta^2$ for small relative turns and faster beyond (the worst case printed in the chapter is 1.3° at
      30° and 30.4° at 90°). Slerp of the quaternion part, which is the relative recipe for rotations, stays
      on the axis at every angle.
    tests:
      - tests/transform/test_keyframe.py::test_axis_problem_body_axis_rotation
      - tests/transform/test_keyframe.py::test_relative_euler_blend_leaves_a_general_axis
    section: The gem's claims, checked
  - id: iii-5-linear-vs-spline
    page: 123
    source: gem
    claim: Experience shows that linear interpolation is best for the scale, shear, rotation and perspective parameters, and splines for the translation.
    status: not-checkable
    why: >-
      A judgement of taste. The chapter shows the trade-off: per-segment linear rules keep each segment
      simple but their rates jump at every key (slerp's angular velocity included), a Catmull-Rom or natural
      spline gives the translation a continuous velocity, and squad does the same for the rotation.
    tests:
      - tests/transform/test_keyframe.py::test_catmull_rom_is_c1_and_natural_is_c2
      - tests/transform/test_keyframe.py::test_squad_angular_velocity_is_continuous_at_keys
      - tests/transform/test_keyframe.py::test_squad_at_one_speed_is_c1_where_the_keys_are_passed
    section: The gem's claims, checked
  - id: iii-5-perspective-linear
    page: 123
    source: gem
    claim: The perspective parameters of a key are interpolated linearly, like the scale, shear and rotation.
    status: not-checkable
    why: >-
      The other half of the same "experience has shown" sentence: a judgement, not a fact. The chapter
      implements it (perspective keys through III.2's decomposition, the perspective vector blended
      linearly) and tests that the keys come back at their times. One thing the gem leaves out has to be
      added for it to make sense: a projective key is defined only up to a factor, and $\lambda M$ has
      $\lambda d^*$ and $\lambda$ times the linear part, so each key is first divided by its $d^*$ (nonzero
      for a nonsingular key). Without that, keys $I$ and $2I$ had a midpoint that is not the identity, and
      $-M$ was refused; now $\lambda M$ gives the same path for every nonzero $\lambda$, tested from
      $10^{-12}$ to $10^{12}$ and for negative $\lambda$.
    tests:
      - tests/transform/test_keyframe.py::test_perspective_keys
      - tests/transform/test_keyframe.py::test_perspective_path_does_not_depend_on_the_scale_of_a_key
    section: "Beyond the gem: smooth rotation, one speed, perspective keys"
  - id: iii-5-cardinal-constant-speed
    page: 123
    source: gem
    claim: >-
      For constant speed the motion must be cut into pieces of equal length in space, so the translation's
      spline must allow even subdivision along its length; a Cardinal spline should be used. (It does allow
      it, once reparameterised by arc length: its own parameter does not give equal distances in equal
      times, as the chapter's speed plot shows.)
    status: confirmed
    tests:
      - tests/transform/test_keyframe.py::test_constant_speed_gives_equal_distances
      - tests/transform/test_keyframe.py::test_constant_speed_speed_is_constant
      - tests/transform/test_keyframe.py::test_constant_speed_across_the_whole_track
    section: The gem's claims, checked
  - id: iii-5-unmatrix-gimbal-branch
    page: 121
    source: code
    claim: "Thomas's unmatrix.c (Graphics Gems II), which the gem builds on: at gimbal lock (cos ry = 0) it sets rx = atan2(-row[2].x, row[1].y)."
    status: corrected
    correction: >-
      The entry should be `row[2].y`: with $r_z = 0$, $R = R_y(\pm 90°) R_x(r_x)$ has $-\sin r_x$ and
      $\cos r_x$ there. The branch is unreachable in double precision anyway, because `cos(asin(±1))` is
      $6 \cdot 10^{-17}$, not 0, and the general formulas then run on rounding noise. `kf.euler_from_matrix`
      reads $r_x$ off $R_z(r_z)^T R$ instead, which rebuilds $R$ to a few ulps at, near and far from the lock.
    tests:
      - tests/transform/test_keyframe.py::test_unmatrix_gimbal_branch_uses_the_wrong_entry
      - tests/transform/test_keyframe.py::test_euler_round_trip_near_gimbal_lock_against_scipy
    section: Errata
