# Claims ledger of GG III.7 (schema: booktools/claims.py). The official errata list (v1.24) has no entry for
# pp. 95-162, so there is no `source: errata` entry: every refuted or corrected item was found by this book.
chapter: III.7
title: Interpolation using Bézier curves
pages: "133-136"
tests:
  - tests/transform/test_bezier_interpolation.py
benchmarks: [bench_bezier_interpolation]
claims:
  - id: iii-7-unimodal
    page: 133
    source: gem
    claim: Bézier curves are unimodal for t in [0, 1].
    status: refuted
    correction: >-
      The Bernstein basis functions are unimodal (each has one maximum, at $t = i/k$); a curve is not: a
      coordinate of a degree-$k$ curve can have up to $k - 1$ interior extrema, and the degree-5 interpolant of
      zig-zag data has four. Possibly damage in our copy of the text.
    tests:
      - tests/transform/test_bezier_interpolation.py::test_bezier_curves_are_not_unimodal
      - tests/transform/test_bezier_interpolation.py::test_bernstein_maximum_is_at_i_over_k
    section: The gem's claims, checked
  - id: iii-7-convex-hull
    page: 133
    source: gem
    claim: A Bézier curve lies in the convex hull of its control polygon and is variation diminishing.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_convex_hull_and_variation_diminishing
    section: The idea
  - id: iii-7-evaluate-derive
    page: 133
    source: gem
    claim: Bézier curves are easy to evaluate, differentiate and subdivide.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_de_casteljau_against_bpoly_random_curves
      - tests/transform/test_bezier_interpolation.py::test_hodograph_is_the_derivative
      - tests/transform/test_bezier_interpolation.py::test_subdivision_by_de_casteljau
    section: The maths
  - id: iii-7-eq2-distinct
    page: 134
    source: gem
    claim: 'Eq. (2) asks for parameters with "$t_i \ne t_i$ for all $i \ne j$".'
    status: corrected
    correction: >-
      $t_i \ne t_j$ for $i \ne j$: distinct nodes, which is exactly when $M$ is nonsingular (Vandermonde
      determinant). Repeated nodes raise `ValueError` when called eagerly.
    tests:
      - tests/transform/test_bezier_interpolation.py::test_bad_inputs
      - tests/transform/test_bezier_interpolation.py::test_repeated_nodes_under_jit_give_nonfinite
    section: The maths
  - id: iii-7-eq3-rhs
    page: 134
    source: gem
    claim: The right-hand side of Eq. (3) ends with $P_k$.
    status: corrected
    correction: It ends with $V_k$; the system is $M P = V$, one per coordinate.
    tests:
      - tests/transform/test_bezier_interpolation.py::test_curve_passes_through_the_data_at_the_nodes
    section: The maths
  - id: iii-7-degree-k
    page: 134
    source: gem
    claim: k + 1 points need a Bézier curve of degree at least k for a solution to exist.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_degree_k_is_needed_and_enough
      - tests/transform/test_bezier_interpolation.py::test_against_scipy_bpoly_and_power_basis
    section: The maths
  - id: iii-7-cost
    page: 134
    source: gem
    claim: Solving Eq. (3) costs $O(k^3)$; with a precomputed inverse no system has to be solved.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_table_path_is_one_product_and_the_solve_path_factors
    section: The maths
  - id: iii-7-max-at-i-over-k
    page: 135
    source: gem
    claim: $B_i^k(t)$ has its maximum at $t = i/k$.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_bernstein_maximum_is_at_i_over_k
    section: The gem's claims, checked
  - id: iii-7-pi-from-vi
    page: 135
    source: gem
    claim: With the nodes $i/k$, $P_i$ is most influenced by $V_i$.
    status: corrected
    correction: >-
      True forwards at every degree ($V_j$ gives its largest weight to $P_j$: row $j$ of $M$ is a binomial
      distribution with mode $j$). For the dependence of $P_i$ on the data, $P = M^{-1} V$, only through
      degree 5: from degree 6 the largest weight of $P_i$ sits on a data point nearer the middle ($P_1$ on $V_2$
      at $k = 6$, on $V_5$ at $k = 12$).
    tests:
      - tests/transform/test_bezier_interpolation.py::test_p_i_is_most_influenced_by_v_i_only_one_way
    section: The gem's claims, checked
  - id: iii-7-any-fixed-nodes
    page: 135
    source: gem
    claim: Any fixed set of k + 1 distinct parameters can be used in the same way.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_exact_inverse_for_other_rational_nodes
      - tests/transform/test_bezier_interpolation.py::test_chebyshev_nodes_better_conditioned_and_no_runge
    section: "Beyond the gem: better nodes"
  - id: iii-7-m-independent
    page: 135
    source: gem
    claim: With the nodes $j/k$ the matrix $M$ does not depend on the data, so it can be inverted once.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_curve_passes_through_the_data_at_the_nodes
      - tests/transform/test_bezier_interpolation.py::test_solve_path_with_equispaced_nodes_equals_table_path
    section: The gem's claims, checked
  - id: iii-7-eq6
    page: 135
    source: gem
    claim: 'Eq. (6): $M_{ji} = B_i^k(j/k) = k!\,(k-j)^{k-i} j^i / (i!\,(k-i)!\,k^k)$.'
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_equation_6_closed_form_of_M
      - tests/transform/test_bezier_interpolation.py::test_bernstein_matrix_matches_exact_M
    section: The maths
  - id: iii-7-m-ii
    page: 135
    source: gem
    claim: The entries of $M$ are introduced as "$M_{ii}$".
    status: corrected
    correction: $M_{ji}$, as Eq. (6) defines them (row $j$ is node $t_j$, column $i$ is $B_i^k$).
    tests:
      - tests/transform/test_bezier_interpolation.py::test_equation_6_closed_form_of_M
    section: The maths
  - id: iii-7-rational
    page: 135
    source: gem
    claim: All the entries of $M$ and $M^{-1}$ are rational and can be held exactly.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_exact_inverse_times_M_is_identity
      - tests/transform/test_bezier_interpolation.py::test_every_row_of_the_inverse_sums_to_one
    section: The gem's claims, checked
  - id: iii-7-32-bit
    page: 136
    source: gem
    claim: A 32-bit long integer holds the exact solution (the tables for orders 2 to 9).
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_32_bit_claim_holds_through_degree_10_and_fails_at_11
    section: The gem's claims, checked
  - id: iii-7-row-denominator
    page: 136
    source: gem
    claim: >-
      The C program tabulates $M^{-1}$ for orders 2 (linear) to 9; element 0 of each row holds the row's
      common denominator.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_integer_tables_reproduce_bzrinter_c
    section: Errata
  - id: iii-7-ib8-typo
    page: 136
    source: code
    claim: The integer tables `IB2` … `IB9` of `bzrinter.c` are the exact inverse matrices.
    status: refuted
    correction: >-
      All 328 integers but one are exact (with least common row denominators). `IB8` (degree 7), row 3, last
      numerator is printed 26836; the exact value is 28636 (two digits swapped). The row's numerators sum to
      23400 instead of its denominator 25200, and its mirror entry (row 4, first numerator) is 28636. The C
      routine's $P_3$ is then off by $-V_7/14$, and every degree-7 curve with $V_7 \ne 0$ misses its six interior
      data points by $B_3^7(j/7)\,V_7/14$.
    tests:
      - tests/transform/test_bezier_interpolation.py::test_integer_tables_reproduce_bzrinter_c
      - tests/transform/test_bezier_interpolation.py::test_module_table_corrects_the_c_typo_and_what_the_typo_does
    section: Errata
  - id: iii-7-one-product
    page: 136
    source: code
    claim: >-
      `BzrCrvInterp` computes each control point, one coordinate at a time, as a single pass over the data with
      the tabulated integers: `R += Input[i] * Interp[i+1] / Denom` in `float`, every term divided by the row's
      `long` denominator; no system is solved.
    status: confirmed
    tests:
      - tests/transform/test_bezier_interpolation.py::test_module_table_corrects_the_c_typo_and_what_the_typo_does
      - tests/transform/test_bezier_interpolation.py::test_table_path_is_one_product_and_the_solve_path_factors
    section: "How far can one go? Conditioning and rounding"
  - id: iii-7-file-name
    page: 136
    source: code
    claim: >-
      The C file is `bzrinter.c`; its header comment calls it `bzrintrp.c` and the repository's README
      `bzinter.c`. It computes control points only, one coordinate at a time, in `float`.
    status: not-checkable
    why: A property of the distributed source file, read from it; nothing to compute.
