# Claims ledger of GG III.1 (Morrison, "Quaternion interpolation with extra spins", pp. 96-97) and its C code
# quatspin.c. Schema: booktools/claims.py. The official errata list (v1.24) has no entry for pp. 95-162 and none
# for quatspin.c, so this ledger has no `source: errata` entries; every refuted or corrected entry was found here.
chapter: III.1
title: Quaternion interpolation with extra spins
pages: "96-97"
tests:
  - tests/transform/test_quaternion.py
benchmarks: [bench_slerp]
claims:
  - id: iii-1-slerp-formula
    page: 96
    source: gem
    claim: >-
      Slerp(A, B; α) = A (A⁻¹B)^α equals the two-term formula sin((1-α)θ)/sin θ · A + sin(αθ)/sin θ · B with
      cos θ = A·B.
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_slerp_equals_exponential_and_power_forms
      - tests/transform/test_quaternion.py::test_k0_agrees_with_scipy_slerp_as_rotations
    section: The maths
  - id: iii-1-spin-formula
    page: 96
    source: gem
    claim: >-
      With φ = θ + kπ, sin(θ - αφ)/sin θ · A + sin(αφ)/sin θ · B interpolates from A to B with k extra spins; it
      stays on the unit sphere and ends at (-1)^k B, the orientation of B.
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_unit_norm_and_agreement_with_the_gems_formula
      - tests/transform/test_quaternion.py::test_endpoints_are_exact
    section: The code
  - id: iii-1-constant-speed
    page: 96
    source: gem
    claim: >-
      Slerp interpolates between two quaternions at a constant speed, along the most direct rotational path
      (for k = 0).
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_constant_angular_speed_and_angular_velocity
      - tests/transform/test_quaternion.py::test_k0_agrees_with_scipy_slerp_as_rotations
      - tests/transform/test_quaternion.py::test_k0_agrees_with_scipy_geometric_slerp_on_the_sphere
    section: The gem's claims, checked
  - id: iii-1-k-cases
    page: 96-97
    source: gem
    claim: >-
      For k = 0 the formula reduces to slerp (shortest path); k = +1 adds one full rotation as α goes from 0 to 1;
      k = -1 goes the long way round.
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_net_turns_are_two_theta_over_two_pi_plus_k
    section: The gem's claims, checked
  - id: iii-1-hemisphere
    page: 97
    source: gem
    claim: >-
      If A and B are on opposite hemispheres (cos θ < 0), the interpolation uses -B instead (the same
      orientation), so that it takes the shorter way.
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_hemisphere_flip
    section: The gem's claims, checked
  - id: iii-1-same-keys
    page: 97
    source: gem
    claim: >-
      When A and B are the same (sin θ = 0) no axis is defined for spinning.
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_degenerate_keys_give_a_constant_path_with_finite_gradients
      - tests/transform/test_quaternion.py::test_degenerate_k0_gradients_are_the_true_ones
    section: The gem's claims, checked
  - id: iii-1-half-turn-axis
    page: 97
    source: gem
    claim: >-
      For orientations 180° apart all rotation paths have the same length, but the quaternions still define an
      axis for spinning.
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_half_turn_apart_still_spins
    section: The gem's claims, checked
  - id: iii-1-hoist
    page: 97
    source: gem
    claim: >-
      θ, φ and sin θ can be computed once, outside the interpolation loop.
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_broadcasting_rules
    section: The gem's claims, checked
  - id: iii-1-golden-values
    page: 96-97
    source: code
    claim: >-
      quatspin.c prints, for A = 1 and B a 45° turn about z, the path at α = 0.25, 0.5, 0.75, 1 for
      k = -1, 0, 1, 2 (six decimals).
    status: confirmed
    tests:
      - tests/transform/test_quaternion.py::test_golden_values_of_quatspin_c
    section: The code
  - id: iii-1-ocr-greek
    page: 97
    source: gem
    claim: >-
      "For k = 0, f equals q ... one full additional rotation is generated as a goes from 0 to 1" (our copy of the
      text).
    status: corrected
    correction: >-
      OCR damage: it reads "φ equals θ" and "as α goes", as φ = θ + kπ makes plain (f, q and a are the Latin
      letters on the keys of the Symbol-font φ, θ, α). The official errata list nothing for these pages. The gem's
      only figure is lost from our copy too (its caption survives); it is re-created in this chapter.
    tests:
      - tests/transform/test_quaternion.py::test_unit_norm_and_agreement_with_the_gems_formula
    section: Figure 1, re-created
  - id: iii-1-c-spin-threshold
    page: 97
    source: code
    claim: >-
      quatspin.c treats A and B as "the same" (the text: sin θ = 0) when 1 - cos θ < 1e-6, and then interpolates
      linearly without spins.
    status: refuted
    correction: >-
      That tolerance is θ < 1.414·10⁻³ (keys 0.16° apart), far above sin θ = 0: three requested turns between keys
      a tenth of a degree apart give none, and nudging a key by a hundredth of a degree brings all three back (a
      jump of the path). Spins need to be dropped only when sin θ ≤ 8ε, where the two keys are one orientation at
      working precision; the module does that, and its path stays continuous down to there.
    tests:
      - tests/transform/test_quaternion.py::test_spins_are_kept_down_to_rounding_level_unlike_quatspin_c
    section: Errata
  - id: iii-1-c-lerp-norm
    page: 97
    source: code
    claim: >-
      In its "same keys" branch quatspin.c returns (1 - α)A + αB, used as an orientation.
    status: refuted
    correction: >-
      That is not a unit quaternion: its norm dips to cos(θ/2), 1 - 2.4·10⁻⁷ at the threshold, at α = 1/2.
      Code that assumes |q| = 1 (a matrix formula with 2 instead of 2/|q|²) then gets a slightly non-orthogonal
      matrix; in float32 that is two ulps. The module always returns unit quaternions.
    tests:
      - tests/transform/test_quaternion.py::test_spins_are_kept_down_to_rounding_level_unlike_quatspin_c
      - tests/transform/test_quaternion.py::test_unit_norm_and_agreement_with_the_gems_formula
    section: Errata
  - id: iii-1-c-acos
    page: 96
    source: code
    claim: >-
      θ = acos(A·B), as in the text and quatspin.c, is an adequate way to compute the angle for the spin formula.
    status: corrected
    correction: >-
      acos carries a relative error of about ε/θ², and the spin formula's weights, of size 1/sin θ, cancel and
      multiply rounding errors by 1/θ. Harmless in double precision above the C code's threshold (about 10⁻¹⁰),
      but a float32 port is wrong by percents for small θ (NaN once A·B rounds to 1). Take θ from the half-angle
      form 2 atan(sin θ/(1 + cos θ)) and the tangent from the difference B - A, as the module does: its float32
      error stays at a few ulps for every θ.
    tests:
      - tests/transform/test_quaternion.py::test_float32_error_envelope_for_small_angles_with_spins
      - tests/transform/test_quaternion.py::test_endpoint_drift_of_the_naive_formula_with_many_spins
    section: Accuracy in float32
