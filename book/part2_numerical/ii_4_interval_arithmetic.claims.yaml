chapter: II.4
title: Interval arithmetic
pages: "61-66"
tests:
  - tests/numerical/test_interval.py
benchmarks: [bench_interval]
extra_pages: []
claims:
  - id: ii-4-three-digit-example
    page: 61
    source: gem
    claim: For the lines 0.000100x + 1.00y = 1.00 and 1.00x + 1.00y = 2.00 the exact solution is x = 1.0001, y = 0.99990 (five digits), while three-digit Gaussian elimination without pivoting gives y = 1.00, x = 0.00.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_book_three_digit_example
    section: The idea
  - id: ii-4-three-answers
    page: 62
    source: gem
    claim: Interval computation lets a program answer "p is definitely in P", "definitely not in P" or "uncertain".
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_three_valued_predicates_against_brute_force
      - tests/numerical/test_interval.py::test_nan_endpoints_mean_empty_and_propagate
    section: The code
  - id: ii-4-endpoint-formulas
    page: 62
    source: gem
    claim: The set definition of + - x / on intervals is equivalent to the endpoint formulas of Eq. (3), with / undefined when 0 is in the divisor.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_every_operation_contains_the_exact_rational_result
      - tests/numerical/test_interval.py::test_against_mpmath_iv
      - tests/numerical/test_interval.py::test_division_by_an_interval_containing_zero_is_defined_and_flagged
    section: The maths
  - id: ii-4-isotony
    page: 63
    source: gem
    claim: Inclusion isotony (Eq. 4) - A in B and C in D imply A * C in B * D - so f(x) lies in the natural extension f(X) for x in X.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_inclusion_isotony_on_nested_intervals
    section: The maths
  - id: ii-4-outward-rounding
    page: 63
    source: gem
    claim: Implemented on a floating-point computer with every endpoint rounded outward, the interval result contains the result of the exact interval computation.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_every_operation_contains_the_exact_rational_result
      - tests/numerical/test_interval.py::test_flush_to_zero_is_handled
      - tests/numerical/test_interval.py::test_overflow_gives_the_largest_finite_lower_bound
      - tests/numerical/test_interval.py::test_signed_zeros_and_exact_results_are_not_widened
    section: The gem's claims, checked
  - id: ii-4-not-inverse-subdistributive
    page: 63
    source: gem
    claim: Subtraction and division are not the inverses of addition and multiplication, and only the subdistributive law A(B + C) in AB + AC holds.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_subdistributivity_holds_and_distributivity_fails
    section: The gem's claims, checked
  - id: ii-4-factor-3
    page: 63
    source: gem
    claim: Interval operations are slower than the corresponding real operations by roughly a factor of 3.
    status: not-checkable
    why: A statement about 1992 software rounding-mode switches on the hardware of the day; the notebook and benchmarks/bench_interval.py re-measure the ratio on today's CPU as information only (timings are never assertions).
    section: The gem's claims, checked
  - id: ii-4-cramer-numerator
    page: 63
    source: gem
    claim: By Cramer's rule x = |1.00 0.000100; 2.00 1.00| / |0.000100 1.00; 1.00 1.00|.
    status: corrected
    correction: The numerator must be $\begin{vmatrix}1.00 & 1.00\\ 2.00 & 1.00\end{vmatrix}$ (right-hand side in the first column); the printed one gives $x \approx -1$. The numerator for $y$ is right.
    tests:
      - tests/numerical/test_interval.py::test_book_three_digit_example
    section: Errata
  - id: ii-4-printed-intervals
    page: 63
    source: gem
    claim: Three-digit interval arithmetic gives X = [0.980, 1.03] and Y = [0.989, 1.02], which contain the exact solution.
    status: corrected
    correction: The printed intervals contain the solution but could not be reproduced. Three-digit outward-rounded Cramer gives $X = [1.00, 1.01]$, $Y = [0.999, 1.01]$ with the data taken as exact, and $X = [0.941, 1.05]$, $Y = [0.969, 1.04]$ with each datum widened by half a unit of its last digit.
    tests:
      - tests/numerical/test_interval.py::test_book_three_digit_example
    section: The gem's claims, checked
  - id: ii-4-newton-formula
    page: 64
    source: gem
    claim: The interval Newton method is X_{n+1} = m(X_n) - F(X_n)/F'(m(X_n)).
    status: corrected
    correction: Moore's method is $X_{n+1} = \bigl(m(X_n) - F(m(X_n))/F'(X_n)\bigr) \cap X_n$; the printed form (arguments exchanged, no intersection) keeps the width 1 forever for $x^2 - 2$ on $[1, 2]$.
    tests:
      - tests/numerical/test_interval.py::test_interval_newton_proves_absence_and_misprinted_form_does_not_contract
    section: The gem's claims, checked
  - id: ii-4-newton-keeps-zeros
    page: 64
    source: gem
    claim: If F has a zero in X_0, it lies in every X_n of the interval Newton method.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_interval_newton_encloses_sqrt2_tightly
      - tests/numerical/test_interval.py::test_no_root_is_ever_lost_on_random_quartics
    section: The gem's claims, checked
  - id: ii-4-newton-empty
    page: 64
    source: gem
    claim: If some X_n is empty, F has no zero in X_0.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_interval_newton_proves_absence_and_misprinted_form_does_not_contract
      - tests/numerical/test_interval.py::test_newton_without_outward_rounding_ends_inverted
    section: The gem's claims, checked
  - id: ii-4-ray-implicit
    page: 65
    source: gem
    claim: For ray tracing implicit surfaces, interval techniques give the smallest root of F(t) = 0 inside guaranteed intervals.
    status: confirmed
    tests:
      - tests/numerical/test_interval.py::test_ray_torus_first_hit_matches_numpy_roots
      - tests/numerical/test_interval.py::test_ray_sphere_first_hit_is_the_near_side
      - tests/numerical/test_interval.py::test_no_root_is_ever_lost_on_random_quartics
    section: The gem's claims, checked
  - id: ii-4-code-bump-one-unit
    page: 61
    source: code
    claim: interval.C makes chopped results outward by bumping an endpoint by one unit in the last place (helpx_).
    status: refuted
    correction: Described in the design notes (the source is not in this project; we test a model of it). The helper increments the second 32-bit word of the double, the low word on big-endian SPARC but the high word on little-endian machines, a step of $2^{32}$ ulps; its carry loop runs an unsigned index with `i >= 0`, which never ends it. Ours steps exactly one ulp.
    tests:
      - tests/numerical/test_interval.py::test_c_helpx_bumps_the_wrong_word_on_little_endian_and_ours_moves_one_ulp
    section: Errata
  - id: ii-4-code-division
    page: 61
    source: code
    claim: interval.C's division refuses divisors that contain zero.
    status: refuted
    correction: It rejects only divisors with an endpoint exactly 0, and then prints a message and continues; $[1, 2]/[-1, 1]$ becomes $[-2, 2]$, which misses quotients such as 15. Ours returns the hull of the extended quotient with a flag.
    tests:
      - tests/numerical/test_interval.py::test_c_division_accepts_minus_one_to_one_and_loses_the_quotient
    section: Errata
  - id: ii-4-code-print
    page: 61
    source: code
    claim: interval.C's print shows the endpoints' bit patterns.
    status: not-checkable
    why: The design notes report that it passes doubles to a %lx format, which is undefined behaviour in C; the source is not available in this project and nothing of it is reused.
