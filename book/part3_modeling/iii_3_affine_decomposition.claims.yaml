# Claims ledger of GG III.3 (schema: booktools/claims.py). The official errata list (v1.24) has no entry for
# pp. 95-162, so there is no `source: errata` entry: every refuted or corrected item was found by this book.
# Pages inside the gem are located from the order of the text (the source has no page breaks) and may be off by one.
chapter: III.3
title: Decomposing linear and affine transformations
pages: "108-116"
tests:
  - tests/transform/test_affine_decomposition.py
benchmarks: [bench_affine_decomposition]
claims:
  - id: iii-3-every-nonsingular-map
    page: 108
    source: gem
    claim: Every nonsingular linear transformation of three-dimensional space is the product of three scales, two shears and one rotation.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_reconstruction_and_factor_properties
      - tests/transform/test_affine_decomposition.py::test_adversarial_matrices
      - tests/transform/test_affine_decomposition.py::test_entries_near_the_overflow_threshold_scale_exactly
    section: The gem's claims, checked
  - id: iii-3-gram-schmidt-factors
    page: 109
    source: gem
    claim: >-
      Gram–Schmidt on the rows $u, v, w$ gives the rotation (rows $u^*, v^*, w^*$) and the three scales, the lengths
      $s_1, s_2, s_3$ before normalisation.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_agrees_with_scipy_householder_qr
      - tests/transform/test_affine_decomposition.py::test_agrees_with_thomas_unmatrix
    section: Gram–Schmidt is a QR factorisation
  - id: iii-3-mirror-rule
    page: 109
    source: gem
    claim: If $\det R = -1$, replace $w^*$ by $-w^*$ and $s_3$ by $-s_3$; in effect this mirrors points in the $xy$-plane.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_reconstruction_and_factor_properties
      - tests/transform/test_affine_decomposition.py::test_exact_rational_factorisation_and_the_s2_misprint
    section: The gem's claims, checked
  - id: iii-3-printed-gram-schmidt-numerics
    page: 109
    source: gem
    claim: >-
      The printed (classical) Gram–Schmidt formulas produce the rotation $R$ of the factorisation. The gem makes no
      floating-point claim and the formulas are exact; the caveat shown in the section: in floating point the
      classical frame is orthogonal only to about $\varepsilon\kappa(L)^2$ in the worst case (modified:
      $\varepsilon\kappa$; in float32 the bound reaches 1 at $\kappa \approx 3\cdot 10^3$), and the world-axis product
      $H_2 H_1 R S$ then misses $L$ (by more than $10^{-3}$ at $\kappa \approx 3\cdot 10^7$ in float64) while
      $R N S$ still holds; Householder QR, the module's default, gives a rotation to rounding error.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_orthogonality_loss_classical_vs_modified_vs_householder
      - tests/transform/test_affine_decomposition.py::test_world_axis_product_needs_an_orthogonal_frame
    section: The gem's claims, checked
  - id: iii-3-tensor-product
    page: 110
    source: gem
    claim: The tensor product $v \otimes \omega = v^{\mathsf T}\omega$ satisfies $\mu (v \otimes \omega) = (\mu \cdot v)\,\omega$, and a shear is $I + \tan\phi\,(n \otimes \omega)$.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_tensor_and_shear_matrix_conventions
    section: Scales and shears
  - id: iii-3-h1-omega
    page: 110
    source: gem
    claim: The first shear is $H_1 = I + \tan\theta\,(v^* \otimes \omega^*)$ with $\tan\theta = v \cdot u^*/s_2$.
    status: corrected
    correction: >-
      $H_1 = I + \tan\theta\,(v^* \otimes u^*)$: the sentence before names the unit vector $u^*$, and the identity
      $v^* H_1 = v^* + (v\cdot u^*/s_2)\,u^*$ holds only with $u^*$ ($v^*$ or $w^*$ in its place fails).
    tests:
      - tests/transform/test_affine_decomposition.py::test_h1_uses_u_star_not_omega
    section: Errata
  - id: iii-3-r-star-divisor
    page: 110
    source: gem
    claim: The direction of the second shear is $r^* = \{(w\cdot u^*)u^* + (w\cdot v^*)v^*\}/(s_2 \tan\psi)$.
    status: corrected
    correction: >-
      The divisor is $s_3 \tan\psi$, not $s_2 \tan\psi$. With $s_2$ the product $S R H_1 H_2$ misses $w$ by exactly
      $(s_3/s_2 - 1)\{(w\cdot u^*)u^* + (w\cdot v^*)v^*\}$ (exact rational check); the identity for $w^* H_2$
      printed two lines later and the basis check on p. 111 both use $s_3$. This changes the result.
    tests:
      - tests/transform/test_affine_decomposition.py::test_exact_rational_factorisation_and_the_s2_misprint
    section: Errata
  - id: iii-3-shear-identities
    page: 110
    source: gem
    claim: >-
      $u^*H_1 = u^*$, $v^*H_1 = v^* + (v\cdot u^*/s_2)u^*$, $w^*H_1 = w^*$, $u^*H_2 = u^*$, $v^*H_2 = v^*$,
      $w^*H_2 = w^* + \{(w\cdot u^*)u^* + (w\cdot v^*)v^*\}/s_3$.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_gem_identities_rowvec
    section: The gem's claims, checked
  - id: iii-3-product
    page: 111
    source: gem
    claim: $L = S * R * H_1 * H_2$, proved by checking it on $u^*, v^*, w^*$.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_exact_rational_factorisation_and_the_s2_misprint
      - tests/transform/test_affine_decomposition.py::test_gem_identities_rowvec
    section: Errata
  - id: iii-3-not-unique
    page: 112
    source: gem
    claim: The decomposition is not unique; Gram–Schmidt in the order $w, u, v$ instead of $u, v, w$ gives other factors.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_other_gram_schmidt_order_gives_other_factors_same_product
    section: The gem's claims, checked
  - id: iii-3-rank2-factors
    page: 112-113
    source: gem
    claim: >-
      A rank-2 map needs one rotation, two scales, one shear and one parallel projection, $L = S R H P$ with
      $P = I - w^* \otimes (w^* - w)$, $w^* = u^* \times v^*$ and $S = \operatorname{diag}(s_1, s_2, 1)$.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_rank2_exact_rational
      - tests/transform/test_affine_decomposition.py::test_rank2_factor_properties
      - tests/transform/test_affine_decomposition.py::test_rank2_without_pivoting_refuses_parallel_u_and_v
    section: The gem's claims, checked
  - id: iii-3-rank2-independent
    page: 113
    source: gem
    claim: >-
      For rank 2, "for simplicity" $u$ and $v$ may be taken linearly independent. Confirmed as the gem states it:
      otherwise the columns are permuted first, a permutation factor that the gem leaves implicit;
      `decompose_linear_rank2(pivot=True)` does this and returns it, and `pivot=False` refuses parallel $u, v$.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_rank2_pivoting_when_u_parallel_to_v
      - tests/transform/test_affine_decomposition.py::test_rank2_without_pivoting_refuses_parallel_u_and_v
    section: The gem's claims, checked
  - id: iii-3-rank2-s0
    page: 114
    source: gem
    claim: $v^* H = v^* + (v\cdot u^*/s_0)\,u^*$.
    status: corrected
    correction: $s_0$ is not defined; it is $s_2$.
    tests:
      - tests/transform/test_affine_decomposition.py::test_rank2_exact_rational
    section: Errata
  - id: iii-3-w-zero
    page: 114
    source: gem
    claim: If $w = 0$, the parallel projection reduces to orthogonal projection into the $u^*v^*$-plane.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_rank2_with_w_zero_is_an_orthogonal_projection
    section: The gem's claims, checked
  - id: iii-3-parallel-is-shear-then-orthogonal
    page: 115
    source: gem
    claim: The parallel projection can be replaced by a shear followed by an orthogonal projection, $P = K * O$.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_rank2_exact_rational
      - tests/transform/test_affine_decomposition.py::test_rank2_factor_properties
    section: The gem's claims, checked
  - id: iii-3-v-equals-w
    page: 115
    source: gem
    claim: In the shear $K = I + \tan\theta\,(n \otimes v)$ of the rank-2 case, $v = w$.
    status: corrected
    correction: >-
      $v = w/|w|$ and $\tan\theta = |w|$ (because $w \cdot w^* = 0$); $v = w$ holds only up to normalisation, and
      $K = I + w^* \otimes w$.
    tests:
      - tests/transform/test_affine_decomposition.py::test_rank2_exact_rational
    section: The gem's claims, checked
  - id: iii-3-affine
    page: 116
    source: gem
    claim: An affine map is factored by factoring its linear part and appending the translation.
    status: confirmed
    tests:
      - tests/transform/test_affine_decomposition.py::test_decompose_compose_affine_round_trips
      - tests/transform/test_affine_decomposition.py::test_compose_affine_order_and_broadcasting
    section: The code
  - id: iii-3-every-singular-affine
    page: 116
    source: gem
    claim: >-
      Every singular affine transformation can be factored into two scales, two shears, one rotation, one
      orthogonal projection and one translation (ranks 0 and 1 being "essentially trivial", p. 112).
    status: refuted
    correction: >-
      Only rank 2 is derived. With nonzero scales the listed factors give rank exactly 2 (scales, shears,
      rotations and translations are invertible, an orthogonal projection onto a plane has rank 2). A zero scale
      does not rescue rank 1: the scale acts first, so with $S = \mathrm{diag}(s_1, 0, 1)$ the kernel contains a
      coordinate axis and only the maps $p \mapsto (p\cdot b)\,a$ with $b$ orthogonal to that axis are reached, not
      a general rank-1 map; rank 0 is reached with $s_1 = s_2 = 0$. The gem's formulas divide by $s_2 = 0$ in both
      cases; a general rank-1 map needs a projection onto a line (exercise on the rank-1 case).
    tests:
      - tests/transform/test_affine_decomposition.py::test_the_singular_affine_factors_have_rank_two
      - tests/transform/test_affine_decomposition.py::test_rank2_rejects_other_ranks
    section: Errata
