chapter: II.5
title: Fast generation of cyclic sequences
pages: "67-76"
tests:
  - tests/numerical/test_cyclic.py
benchmarks: []
claims:
  - id: ii-5-eq-2-2
    page: 67
    source: errata
    claim: "Eq. (2.2) is printed as a := a - c (c = v1 + v2); the errata correct it to a := c - a, which alternates v1, v2."
    status: confirmed
    correction: "As printed, 5, 9 gives 5, -9, -23, -37, ...; a := c - a gives 5, 9, 5, 9."
    tests:
      - tests/numerical/test_cyclic.py::test_two_cycle_errata_fix_and_printed_equation
    section: Errata
  - id: ii-5-trigger3-columns
    page: 68
    source: gem
    claim: "From r1 = 0, r2 = 1 the two lines r1 ^= r2; r2 ^= r1 give the columns r1 [1 1 0], r2 [0 1 1]: a register is zero once in three steps."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_trigger3_columns_of_p68
    section: The idea
  - id: ii-5-swap-brigade
    page: 68
    source: gem
    claim: "Rotating [a, b, c] by exchanging locations (1, 2) and (2, 3) costs six instructions and three registers; the brigade method needs N + 1 registers and N + 1 assignments (Eq. (3.1))."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_xor_swaps_and_the_two_line_code_p68_69
    section: The idea
  - id: ii-5-restoring-double-swap
    page: 69
    source: gem
    claim: "Three passes of the two-line xor code act like two passes of the three-line xor swap, the identity in six steps; the two-line code yields the sequence [r1, r1 xor r2, r2]."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_xor_swaps_and_the_two_line_code_p68_69
    section: The idea
  - id: ii-5-xor-cycle3
    page: 69
    source: gem
    claim: "Three values cycle in three registers with three xors (a = c1, b = c1^c2, c = c1^c2^c3; a ^= b; b ^= c; b ^= a), c never written; a runs c1, c2, c3."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_xor_cycle3_values_any_dtype_and_float_bit_patterns
    section: The idea
  - id: ii-5-xor-mixed-types
    page: 69
    source: gem
    claim: "With xor the cycled elements may be integers, pointers or floats; arithmetic would not permit this."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_xor_cycle3_values_any_dtype_and_float_bit_patterns
    section: The idea
  - id: ii-5-cycle-123
    page: 69
    source: code
    claim: "The companion code has a two-register variant that produces the cycle 1, 2, 3."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_xor_cycle123
    section: The gem's claims, checked
  - id: ii-5-linear-fractional
    page: 70
    source: gem
    claim: "The linear fractional function F(x) = (2x - 1)/(x + 1) satisfies F^6(x) = x (Yale 1975)."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_linear_fractional_map_has_period_6
    section: The gem's claims, checked
  - id: ii-5-fourfold-sign
    page: 71
    source: gem
    claim: "The fourfold rotation [[0, -1], [1, 0]] is the product [[1, 1], [0, 1]] [[1, 0], [-1, 1]] [[1, 1], [0, 1]]."
    status: corrected
    correction: "That product is [[0, 1], [-1, 0]] (the clockwise turn); [[0, -1], [1, 0]] is [[1, -1], [0, 1]] [[1, 0], [1, 1]] [[1, -1], [0, 1]]."
    tests:
      - tests/numerical/test_cyclic.py::test_quarter_turn_corrected_and_printed_signs
    section: Errata
  - id: ii-5-shear-product
    page: 71
    source: gem
    claim: "The product of a y shear and an x shear is [[±1, 1], [±m - 2, m ∓ 1]] with trace m; (XY)^N = I for (m, N) = (-1, 3), (0, 4), (1, 6)."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_shear_product_trace_det_and_minimal_period
    section: Shears, traces and roots of unity
  - id: ii-5-roots-m-2
    page: 71
    source: gem
    claim: "z = (m ± sqrt(m^2 - 4))/2 represents roots of unity z^N = 1 for N = 1, 2, 3, 4, 6 with m = 2, -2, -1, 0, 1; the matrix solutions of (XY)^N = I are (m, N) = (-1, 3), (0, 4), (1, 6). (A statement about the roots: m = 2 gives z = 1, m = -2 gives z = -1. The gem does not say the shear pair has period 1 or 2, and it has not: for m = ±2 the product is a Jordan block ±(I + nilpotent) of infinite order.)"
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_shear_product_trace_det_and_minimal_period
    section: Shears, traces and roots of unity
  - id: ii-5-no-new-n
    page: "71-72"
    source: gem
    claim: "The solutions N = 3, 4, 6 enumerate the N-gons that tile the plane, and a search of three-instruction, three-register shear programs with small multipliers found no new N."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_crystallographic_restriction_by_enumeration
      - tests/numerical/test_cyclic.py::test_three_register_shear_programs_find_no_new_period_p71
    section: The crystallographic restriction
  - id: ii-5-hex-6-2
    page: 72
    source: gem
    claim: "a = b = 1; a := a + b; b := b + not(a) gives a: [1 2 0 -3 -4 -2], b: [1 -2 -3 -1 2 3]; arrays of length seven suffice (p. 70)."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_hex_cycle_table_of_eq_6_2_and_seven_entry_tables
      - tests/numerical/test_cyclic.py::test_hex_cycle_matches_python_model_for_offsets_and_starts
      - tests/numerical/test_cyclic.py::test_int8_hexagon_wraps_like_c_and_keeps_period_dividing_6
    section: "Six values: the hexagon counter"
  - id: ii-5-c-zero-lag
    page: 72
    source: gem
    claim: "With c = 0 the values in register a lag those in b by two steps (a 120 degree phase)."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_hexagon_without_offset_a_lags_b_by_two_steps
    section: The gem's claims, checked
  - id: ii-5-offset-positive
    page: 72
    source: gem
    claim: "With a > 0, b > 0 and 2c > a + b the sequence in a is always positive."
    status: corrected
    correction: "The c-offset form is lost, but the text pins it down: it must be Eq. (6.2) at c = -1, move the hexagon along a, and make a lag b by two steps at c = 0, and a := a + b; b := b - a + c is the only one-constant form that does all three. Register a then runs a, a + b, c + b, 2c - a, 2c - a - b, c - b, so the printed condition is not enough ((a, b, c) = (1, 2, 2) reaches 0, (1, 12, 7) reaches -5). With a, b > 0, a stays positive exactly when 2c > a + b and b < c."
    tests:
      - tests/numerical/test_cyclic.py::test_offset_hexagon_positivity_condition_p72
      - tests/numerical/test_cyclic.py::test_hex_cycle_matches_python_model_for_offsets_and_starts
    section: "Six values: the hexagon counter"
  - id: ii-5-trigger6-tests
    page: 73
    source: code
    claim: "The sixfold registers (t1 += t2; t2 += not t1) give distinct states, and each test named testXXXXXX fires in the pattern of its name."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_trigger6_states_and_cycle_values
      - tests/numerical/test_cyclic.py::test_every_trigger_pattern_against_modulo_mask
    section: Triggers
  - id: ii-5-trigger-convexity
    page: 72
    source: gem
    claim: "2-in-6 and 3-in-6 triggers with non-adjacent phases cannot be made by replacing the equality test with an inequality: the states form a convex polygon, and a half-plane cuts off a run of adjacent vertices."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_one_inequality_cuts_only_runs_of_adjacent_states_p72
    section: Triggers
  - id: ii-5-cycle6-table
    page: 70
    source: code
    claim: "Six arbitrary values cycle through a seven-entry table addressed by the hexagon register (cycl6)."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_trigger6_states_and_cycle_values
    section: "Six values: the hexagon counter"
  - id: ii-5-prn-mod-1
    page: 73
    source: gem
    claim: "xor suggests pseudo-random number (RPN) generation on the field of integers mod 1."
    status: corrected
    correction: "PRN, on the integers mod 2 (GF(2)); the integers mod 1 have one element."
    tests:
      - tests/numerical/test_cyclic.py::test_gf2_cycle7_table_leads_and_printed_listing
    section: Errata
  - id: ii-5-cycle7-listing
    page: 73
    source: gem
    claim: "The cycle by seven is the four lines b ^= a; c ^= b; a ^= c; c ^= b, yielding the table that follows."
    status: corrected
    correction: "The four printed lines have period 3 and the first three period 7 in another order; the table is produced by a ^= b; b ^= c; c ^= a."
    tests:
      - tests/numerical/test_cyclic.py::test_gf2_cycle7_table_leads_and_printed_listing
    section: Errata
  - id: ii-5-cycle7-leads
    page: 73
    source: gem
    claim: "In the table column A leads B by two steps, B leads C by two, C leads A by three; zeros can appear when two registers start equal."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_gf2_cycle7_table_leads_and_printed_listing
    section: "Seven: xor shears over GF(2)"
  - id: ii-5-n-minus-1
    page: 73
    source: gem
    claim: "Each column takes on all N - 1 possible arrangements of xor among the three variables."
    status: corrected
    correction: "All 2^3 - 1 = 7 non-zero arrangements (N = 7 here, so N - 1 = 6 is wrong)."
    tests:
      - tests/numerical/test_cyclic.py::test_gf2_cycle7_table_leads_and_printed_listing
    section: Errata
  - id: ii-5-fifteen
    page: 74
    source: gem
    claim: "Four registers give 2^4 - 1 = 15 states, 15 = (2^2 + 1)(2^2 - 1), revealing a subcycle of 5."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_four_registers_give_15_states_with_a_5_subcycle_and_three_shears_do_not
    section: Exercises
  - id: ii-5-gcm
    page: 74
    source: gem
    claim: "Concurrent loops of relatively prime length resynchronise after the product (the GCM) of their lengths."
    status: corrected
    correction: "The least common multiple (LCM), equal to the product for relatively prime lengths."
    tests:
      - tests/numerical/test_cyclic.py::test_concurrent_cycles_resynchronise_after_the_lcm_and_fermat
    section: Errata
  - id: ii-5-fermat
    page: 74
    source: gem
    claim: "By Fermat's theorem 11 and 13 (and any prime p) are factors of 2^{p-1}, here 2^10 - 1 and 2^12 - 1."
    status: corrected
    correction: "Factors of 2^{p-1} - 1 (an odd prime divides no power of two)."
    tests:
      - tests/numerical/test_cyclic.py::test_concurrent_cycles_resynchronise_after_the_lcm_and_fermat
    section: Errata
  - id: ii-5-cycle24
    page: 75
    source: gem
    claim: "a = 4, b = 3; a := (a - b) & 15; b := b xor a cycles modulo 24, with a and b in [1, 15] and never equal."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_cycle24_table_triggers_and_ranges
      - tests/numerical/test_cyclic.py::test_cycle24_from_other_starts_matches_model
    section: Twenty-four
  - id: ii-5-cycle24-triggers
    page: 75
    source: gem
    claim: "The tests b = 1, a = 4, b = 7, b = 12 give 24:1, 12:1, 8:1 and 6:1 rates, at most one true per step; only 3-in-24 is slightly non-uniform; the table fragment reads 9 7 2 11 15 12 | 2 5 7 12 3 15."
    status: confirmed
    tests:
      - tests/numerical/test_cyclic.py::test_cycle24_table_triggers_and_ranges
    section: Twenty-four
  - id: ii-5-speed
    page: 70
    source: gem
    claim: "The modulus costs about an integer division and the restarting counter a large branch penalty, so the register cycles are faster."
    status: not-checkable
    why: "A statement about 1990 pipelined CPUs and hand-written inner loops. Today a remainder by a compile-time constant is compiled to a multiply and a shift, and when all values are wanted at once a vectorised i % N needs no loop at all; the page times the register scan, a scan with i % 6 and the vectorised modulo (informational, machine-dependent)."
    section: Does it still pay?
