# Claims ledger of GG III.2 (Goldman, "Decomposing projective transformations", pp. 98-107).
# Schema: booktools/claims.py. The official errata list (v1.24) has no entry for pp. 95-162, so this ledger
# has no `source: errata` entries; every refuted or corrected entry was found by this chapter. III.2 has no C code.
chapter: III.2
title: Decomposing projective transformations
pages: "98-107"
tests:
  - tests/transform/test_projective_decomposition.py
benchmarks: []
claims:
  - id: iii-2-common-denominator
    page: 98-99
    source: gem
    claim: >-
      A projective map divides all three coordinates by the same affine expression; in homogeneous
      coordinates it is the matrix $\begin{bmatrix} L & N^{\mathsf t} \\ T & d\end{bmatrix}$, acting by
      $P_{\text{new}} = (P L + T)/(P\cdot N + d)$.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_blocks_and_the_row_vector_boundary
    section: Conventions

  - id: iii-2-p-star-l-plus-t
    page: 99
    source: gem
    claim: 'The affine map acts by "$P_{\text{new}} = P^* * A = P^* L + T$".'
    status: corrected
    correction: >-
      The last expression is $P L + T$: the $3\times3$ block $L$ multiplies $P$, not $P^* = (P, 1)$. A misprint
      (or damage in the text used here); the matrix product $P^* * A$ itself is right.
    tests:
      - tests/transform/test_projective_decomposition.py::test_blocks_and_the_row_vector_boundary
    section: Conventions

  - id: iii-2-4d-view-useless
    page: 99
    source: gem
    claim: >-
      Reading a projective matrix as a linear map of 4-space followed by the division by w is correct but not
      geometrically meaningful as a decomposition of the 3-D map.
    status: not-checkable
    why: A judgement about what is meaningful, not a statement that a computation can confirm or refute.

  - id: iii-2-product-formula
    page: 100
    source: gem
    claim: >-
      $\begin{bmatrix} L & N^{\mathsf t} \\ T & d\end{bmatrix} = \begin{bmatrix} L & 0 \\ T & 1\end{bmatrix}
      \begin{bmatrix} I & \Omega^{\mathsf t} \\ 0 & d - T\Omega^{\mathsf t}\end{bmatrix}$ with
      $L\,\Omega^{\mathsf t} = N^{\mathsf t}$: an affine map followed by a pure projective map (the second
      decomposition).
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_affine_then_projective_reconstructs
      - tests/transform/test_projective_decomposition.py::test_exact_rational_decomposition_2
      - tests/transform/test_projective_decomposition.py::test_agrees_with_thomas_unmatrix_perspective_partition
    section: The gem's claims, checked

  - id: iii-2-singular-l
    page: 100
    source: gem
    claim: >-
      The second decomposition works for nonsingular $L$, and also for singular $L$ provided $N$ is in the
      image of $L^{\mathsf t}$.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_singular_l_with_n_in_the_image
    section: "Second decomposition: affine, then pure projective"

  - id: iii-2-pure-projective-planes
    page: 101
    source: gem
    claim: >-
      The pure projective map $P \mapsto P/(P\cdot\Omega + d^*)$ fixes the plane $P\cdot\Omega + d^* = 1$,
      sends the plane $S: P\cdot\Omega + d^* = 0$ to infinity, maps the plane at infinity to a finite plane,
      and maps planes at a fixed distance from $S$ to planes at another fixed distance from $S$.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_pure_projective_geometry
    section: The gem's claims, checked

  - id: iii-2-signed-distance
    page: 101
    source: gem
    claim: '$(P\cdot\Omega + d^*)$ = signed distance to the plane $S$.'
    status: corrected
    correction: >-
      It is $|\Omega|$ times the signed distance; equal only when $|\Omega| = 1$. The conclusion drawn from it
      (planes at a fixed distance from $S$ go to planes at a fixed distance) is unaffected, because the factor
      is the same for all of them.
    tests:
      - tests/transform/test_projective_decomposition.py::test_pure_projective_geometry
    section: Errata

  - id: iii-2-dstar-zero-is-perspective
    page: 102
    source: gem
    claim: >-
      If $d^* = 0$ then $\operatorname{Det}(M^*) = 0$ and $M^*$ is the perspective projection from the
      origin onto the plane $P\cdot\Omega = 1$.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_pure_projective_geometry
      - tests/transform/test_projective_decomposition.py::test_decomposition_4_equals_decomposition_2_when_singular
    section: The gem's claims, checked

  - id: iii-2-d-equals-t-omega
    page: 102, 106
    source: gem
    claim: >-
      The condition for $d^* = 0$ is printed "$d = * \Omega^{\mathsf t}$" (p. 102) and, in the summary,
      "$d = 1 * \Omega^{\mathsf t}$" (p. 106).
    status: corrected
    correction: >-
      A symbol is missing or damaged: the condition is $d = T * \Omega^{\mathsf t}$ (that is
      $d^* = d - T\Omega^{\mathsf t} = 0$). Read literally, "$d = 1 * \Omega^{\mathsf t}$" compares $d$ with the
      sum of the entries of $\Omega$, which is wrong unless $T = (1, 1, 1)$.
    tests:
      - tests/transform/test_projective_decomposition.py::test_exact_rational_decompositions_3_and_4
      - tests/transform/test_projective_decomposition.py::test_decomposition_4_equals_decomposition_2_when_singular
    section: Errata

  - id: iii-2-perspective-factor-singular
    page: 102-103
    source: gem
    claim: >-
      A projective map with a perspective factor must be singular; conversely, a singular $M$ with
      nonsingular $L$ has one.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_opengl_frustum_is_nonsingular_projective
      - tests/transform/test_projective_decomposition.py::test_tolerance_contract_for_nearly_singular_matrices
      - tests/transform/test_projective_decomposition.py::test_decomposition_4_equals_decomposition_2_when_singular
    section: The gem's claims, checked

  - id: iii-2-eye-not-at-infinity
    page: 103
    source: gem
    claim: >-
      The eye $E$, a nonzero vector with $E * M = 0$ (an eigenvector for the eigenvalue 0), cannot lie at
      infinity when $L$ is nonsingular.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_exact_rational_decompositions_3_and_4
      - tests/transform/test_projective_decomposition.py::test_perspective_then_affine_recovers_a_planted_eye_and_plane
    section: "Third decomposition: perspective, then affine"

  - id: iii-2-perspective-then-affine
    page: 103-104
    source: gem
    claim: >-
      With $S$ the plane $P\cdot N + d = 1$ and $R$ the perspective projection from $E$ onto $S$,
      $M = R * A$ (the third decomposition); the perspective matrix itself is not given, only cited.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_exact_rational_decompositions_3_and_4
      - tests/transform/test_projective_decomposition.py::test_perspective_then_affine_recovers_a_planted_eye_and_plane
      - tests/transform/test_projective_decomposition.py::test_perspective_matrix_geometry
    section: The gem's claims, checked

  - id: iii-2-plane-scale
    page: 103
    source: gem
    claim: >-
      The plane of the third decomposition is $S: P\cdot N + d = 1$, on which the denominator of $M$ is 1 and
      $M$ acts as its affine part $A$.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_the_plane_of_the_perspective_factor
      - tests/transform/test_projective_decomposition.py::test_perspective_decompositions_are_scale_invariant
    section: The gem's claims, checked

  - id: iii-2-affine-then-perspective
    page: 104-105
    source: gem
    claim: >-
      $M = A * R'$, where $R'$ is the perspective projection from $A(E)$ onto $A(S)$ (the fourth
      decomposition), valid when $A(S)$ does not collapse and $A(E)$ is neither on $A(S)$ nor at infinity.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_exact_rational_decompositions_3_and_4
      - tests/transform/test_projective_decomposition.py::test_shadow_projection_decompositions
      - tests/transform/test_projective_decomposition.py::test_decomposition_4_equals_decomposition_2_when_singular
    section: "Fourth decomposition: affine, then perspective"

  - id: iii-2-standard-case
    page: 106
    source: gem
    claim: >-
      In the standard case (the fourth decomposition: $\det M = 0$, $\det L \ne 0$) a projective
      transformation decomposes into a nonsingular affine transformation followed by a perspective projection.
      Checked, with the scope made explicit: the hypothesis $\det L \ne 0$ fails for every projection onto a
      plane through the origin ($\det L = (c - \nu\cdot e)^2 c$ for the plane $\nu\cdot p = c$), the ground
      shadow onto $z = 0$ included, but a translation of the output restores it: with $T_v M = R'A'$
      ($v = (0, 0, 1)$), $M = (T_{-v}R'T_v)(T_{-v}A')$, a nonsingular affine map followed by the perspective
      from $A'(E) - v$ onto $z = 0$. An eye very far from its plane or very near it makes $L$ ill-conditioned
      ($\operatorname{cond}(L) \ge \max(|k/c|, |c/k|)$, $k = c - \nu\cdot e$) and is refused by default.
      Left implicit by the text: $\det M = \det L \cdot d^*$, with which the fourth decomposition is the
      second with $d^* = 0$ and the "eigenvector" of the third is $E = (-L^{-1}t, 1)$.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_plane_through_the_origin_after_a_translation
      - tests/transform/test_projective_decomposition.py::test_perspective_onto_a_plane_through_the_origin_has_singular_l
      - tests/transform/test_projective_decomposition.py::test_refusals_of_the_perspective_decompositions
      - tests/transform/test_projective_decomposition.py::test_affine_then_projective_reconstructs
    section: The gem's claims, checked

  - id: iii-2-three-scales-two-shears
    page: 106
    source: gem
    claim: >-
      By GG III.3 the affine factor is the product of three scales, two shears, one rotation and one
      translation. (The module's affine factorisation reports three shear coefficients, $xy$, $xz$, $yz$, in
      local axes; they are GG III.3's two shears $h_1$, $h_2$ along general directions, $L = h_2 h_1 R\,
      \operatorname{diag}(s)$.)
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_affine_factor_is_three_scales_two_shears_one_rotation_one_translation
    section: The code

  - id: iii-2-not-unique
    page: 107
    source: gem
    claim: >-
      The decomposition of a singular projective transformation is not unique. Shown by the plane of the
      perspective factor: every plane $n\cdot p + d = s$, $s \ne 0$, gives other factors with the same
      product (the eye is determined, the plane and the affine factor are not), besides the non-uniqueness
      of the affine factorisation that the text names.
    status: confirmed
    tests:
      - tests/transform/test_projective_decomposition.py::test_perspective_factorisation_is_not_unique
      - tests/transform/test_projective_decomposition.py::test_the_plane_of_the_perspective_factor
    section: The gem's claims, checked
