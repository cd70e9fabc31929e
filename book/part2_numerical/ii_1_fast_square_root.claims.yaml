chapter: II.1
title: IEEE fast square root
pages: "48"
tests:
  - tests/numerical/test_fastsqrt.py
benchmarks: [bench_fastsqrt]
claims:
  - id: ii-1-lalonde-dawson
    page: 48
    source: gem
    claim: >-
      The gem reimplements the table square root of Lalonde and Dawson (GG I, p. 403): halve the exponent, look the
      root of the significand up in a table indexed by the exponent's parity and the top fraction bits.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_ieee_bound_holds_and_is_tight_for_every_table_size
      - tests/numerical/test_fastsqrt.py::test_float32_table_14_exhaustively_over_every_float_of_1_to_4
      - tests/numerical/test_fastsqrt.py::test_scaling_exact_at_powers_of_four_and_monotone
    section: The maths
  - id: ii-1-lower-edge-table
    page: 48
    source: code
    claim: >-
      init_sqrt_tab stores, for each bucket, the top 20 fraction bits of the library sqrt of the bucket's lower
      edge (a double with a zero low word), for even exponents in the first half and odd ones in the second.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_c_mode_is_bit_exact_against_the_struct_model
      - tests/numerical/test_fastsqrt.py::test_c_table_rounding_never_moves_a_20_bit_entry
    section: The C's behaviour, bit for bit
  - id: ii-1-from-below
    page: 48
    source: code
    claim: >-
      A table of lower-edge roots errs only low: with the low word cleared the result never exceeds the root, is
      exact at powers of four and monotone, with relative error above -(2^-n + 2^-m) for 2^n entries of m bits.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_ieee_bound_holds_and_is_tight_for_every_table_size
      - tests/numerical/test_fastsqrt.py::test_c_mode_lower_bound_matches_the_ieee_mode_with_the_low_word_zeroed
      - tests/numerical/test_fastsqrt.py::test_scaling_exact_at_powers_of_four_and_monotone
    section: The maths
  - id: ii-1-improves
    page: 47
    source: gem
    claim: >-
      The part introduction presents the gem as a fast approximation to the IEEE square root that improves upon
      the technique of an earlier gem (Lalonde and Dawson, GG I).
    status: not-checkable
    why: >-
      GG I's code is not among this book's sources, so the two routines cannot be run side by side. What Hill's
      text says it adds (the double format, the table dumped as C source, the word-order constant) is checked in
      the entries of this ledger; the method and its accuracy, about 2^-n for 2^n entries, are the same table's.
    section: The gem's claims, checked
  - id: ii-1-dump-table
    page: 48
    source: gem
    claim: An extra routine dumps the table as C source, which can be compiled separately so that no table is built at run time.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_c_mode_matches_a_c_program_and_a_dumped_table
    section: The gem's claims, checked
  - id: ii-1-table-size
    page: 48
    source: code
    claim: SQRT_TAB_SIZE is 16384 int entries (64 KiB) with MANT_SHIFTS = 7.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_table_memory_and_word_order
      - tests/numerical/test_fastsqrt.py::test_any_power_of_two_is_a_valid_table_size_and_the_shift_rule
    section: The gem's claims, checked
  - id: ii-1-ieee-double
    page: 48
    source: gem
    claim: The new routine uses the IEEE double-precision format.
    status: corrected
    correction: >-
      It reads and rewrites only the most significant 32-bit word (the top 20 fraction bits) and leaves the input's
      low 32 bits in the result, so it is a double-format routine with about 14 correct bits (for 16384 entries):
      $-(2^{-n} + 2^{-20}) < \varepsilon < 2^{-21}$ for positive normal doubles.
    tests:
      - tests/numerical/test_fastsqrt.py::test_c_mode_bounds_overestimate_and_non_monotonicity_for_every_table_size
      - tests/numerical/test_fastsqrt.py::test_c_mode_is_bit_exact_against_the_struct_model
    section: The gem's claims, checked
  - id: ii-1-most-sig-offset
    page: 48
    source: gem
    claim: On some architectures the order of the two words is reversed; MOST_SIG_OFFSET (one or zero) selects the most significant word.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_table_memory_and_word_order
    section: The C's behaviour, bit for bit
  - id: ii-1-power-of-four
    page: 48
    source: gem
    claim: The table size SQRT_TAB_SIZE can be changed but must be a power of four.
    status: refuted
    correction: >-
      Any power of two $2^n$, $1 \le n \le 21$, works with MANT_SHIFTS $= 21 - n$; the error bound
      $-(2^{-n} + 2^{-20}) < \varepsilon$ holds for every $n$, odd or even (8192 entries: about $2^{-13}$).
    tests:
      - tests/numerical/test_fastsqrt.py::test_any_power_of_two_is_a_valid_table_size_and_the_shift_rule
      - tests/numerical/test_fastsqrt.py::test_ieee_bound_holds_and_is_tight_for_every_table_size
      - tests/numerical/test_fastsqrt.py::test_c_mode_bounds_overestimate_and_non_monotonicity_for_every_table_size
    section: The maths
  - id: ii-1-mant-shifts
    page: 48
    source: gem
    claim: If the table size is quadrupled, MANT_SHIFTS must be decreased by two.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_any_power_of_two_is_a_valid_table_size_and_the_shift_rule
    section: The maths
  - id: ii-1-ocr-mant-shifts
    page: 48
    source: gem
    claim: '"subtract two from 3MANT_SHIFTS"'
    status: corrected
    correction: An OCR slip in the text we work from; it reads "subtract two from MANT_SHIFTS".
    tests:
      - tests/numerical/test_fastsqrt.py::test_any_power_of_two_is_a_valid_table_size_and_the_shift_rule
    section: Errata
  - id: ii-1-unsigned-exponent
    page: 48
    source: code
    claim: fsqrt removes the bias from the high word's top 12 bits in unsigned arithmetic and halves the exponent with a logical shift.
    status: confirmed
    tests:
      - tests/numerical/test_fastsqrt.py::test_c_mode_is_bit_exact_against_the_struct_model
      - tests/numerical/test_fastsqrt.py::test_c_mode_matches_a_c_program_and_a_dumped_table
    section: The C's behaviour, bit for bit
  - id: ii-1-kept-low-word
    page: 48
    source: code
    claim: fsqrt returns the tabulated root of x's bucket with x's exponent halved, an approximation from below like the table it comes from.
    status: corrected
    correction: >-
      The low 32 fraction bits of the result are the input's, never cleared: the result can exceed $\sqrt{x}$ by up
      to $2^{-21}$ relative (just above a power of four) and is not monotone in $x$ within a bucket. Clearing the
      low word (compat="ieee") gives $\varepsilon \le 0$ and monotonicity.
    tests:
      - tests/numerical/test_fastsqrt.py::test_c_mode_bounds_overestimate_and_non_monotonicity_for_every_table_size
      - tests/numerical/test_fastsqrt.py::test_struct_model_keeps_the_low_word_and_is_not_monotone
      - tests/numerical/test_fastsqrt.py::test_scaling_exact_at_powers_of_four_and_monotone
    section: The gem's claims, checked
  - id: ii-1-special-values
    page: 48
    source: code
    claim: fsqrt special-cases only f == 0.0; every other double goes through the exponent arithmetic and the table.
    status: corrected
    correction: >-
      That mishandles the rest: $-4 \to -0$, $-1 \to +\infty$, $+\infty \to 2^{512}$, NaN $\to$ a finite number,
      subnormals too large by a factor that grows as they shrink: $10^{-310} \to 1.06 \cdot 10^{-154}$ (true
      $10^{-155}$, a factor 10.6), the smallest, $2^{-1074}$, by $2^{25.5}$. compat="ieee" follows IEEE 754 sqrt
      ($\pm0$, NaN for negatives, $+\infty$, NaN) and normalises subnormals.
    tests:
      - tests/numerical/test_fastsqrt.py::test_c_special_values_as_the_notes_report
      - tests/numerical/test_fastsqrt.py::test_ieee_special_values
      - tests/numerical/test_fastsqrt.py::test_c_mode_is_bit_exact_against_the_struct_model
    section: Errata
  - id: ii-1-fast
    page: 48
    source: gem
    claim: The routine is a fast approximation to the IEEE square root.
    status: not-checkable
    why: >-
      A speed claim about 1992 machines, and timings are never test assertions. Measured today (the notebook and
      benchmarks/bench_fastsqrt.py): the lookup is slower than jnp.sqrt on the CPUs we ran, and less accurate;
      sqrt is one pipelined vector instruction, the lookup a dozen integer operations and a gather.
    section: The gem's claims, checked
