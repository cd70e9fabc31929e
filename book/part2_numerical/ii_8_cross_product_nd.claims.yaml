chapter: II.8
title: Cross product in four dimensions and beyond
pages: "84-88"
tests:
  - tests/numerical/test_wedge.py
benchmarks: [bench_wedge]
claims:
  - id: ii-8-cross-3d-formula
    page: 84
    source: gem
    claim: In rectangular coordinates u x v = (u2 v3 - u3 v2, u3 v1 - u1 v3, u1 v2 - u2 v1), the determinant with the basis vectors in the first row; it is perpendicular to u and v with length |u||v| sin(angle).
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_and_cross_nd_reproduce_numpy_cross_with_the_right_sign
      - tests/numerical/test_wedge.py::test_cross_nd_equals_exact_cofactor_determinants_and_gram_volume
    section: The code
  - id: ii-8-printed-formulas
    page: "84-85"
    source: gem
    claim: The determinant for u x v, the component formula ("u1 v2, - u2 v1"), and the entries "(u_i, v_j)" of the tensor product and "(u_i v_i - u_i v_i)" of the wedge product, as printed.
    status: corrected
    correction: Damage in the text we work from. The determinant is det[e_x, e_y, e_z; u1, u2, u3; v1, v2, v3], the comma is stray, and the entries are $u_iv_j$ and $u_iv_j - u_jv_i$ (checked exactly on integer vectors in dimensions 3, 4 and 7).
    tests:
      - tests/numerical/test_wedge.py::test_wedge_entries_are_the_bivector_components_exactly
      - tests/numerical/test_wedge.py::test_tensor_product_row_and_column_forms_and_noncommutativity
    section: Errata
  - id: ii-8-tensor-product
    page: 84
    source: gem
    claim: "The tensor product u (x) v = u^t v has entries u_i v_j, satisfies w (u (x) v) = (w . u) v (row vectors), and is not commutative."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_tensor_product_row_and_column_forms_and_noncommutativity
    section: Tensor and wedge products
  - id: ii-8-wedge-algebra
    page: 85
    source: gem
    claim: "The wedge u ^ v = u (x) v - v (x) u satisfies u ^ u = 0, u ^ v = -v ^ u, u ^ cv = c(u ^ v) = (cu) ^ v and u ^ (v + w) = u ^ v + u ^ w, in any dimension."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_identities_in_n_dimensions
    section: The gem's claims, checked
  - id: ii-8-nonassociative
    page: 85
    source: gem
    claim: The wedge product is not associative, u (v ^ w) != (u ^ v) w^t in general.
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_is_not_associative
    section: The gem's claims, checked
  - id: ii-8-jacobi
    page: 85
    source: gem
    claim: "Jacobi identity: u (v ^ w) + v (w ^ u) + w (u ^ v) = 0."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_identities_in_n_dimensions
    section: The gem's claims, checked
  - id: ii-8-lagrange
    page: 85
    source: gem
    claim: "Lagrange identity: r (u ^ v) s^t = (r . u)(s . v) - (r . v)(s . u)."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_identities_in_n_dimensions
      - tests/numerical/test_wedge.py::test_wedge_entries_are_the_bivector_components_exactly
    section: The gem's claims, checked
  - id: ii-8-cross-length
    page: 85
    source: gem
    claim: The cross product satisfies u . (u x v) = v . (u x v) = 0 and |u x v| = |u|^2 |v|^2 sin^2(angle).
    status: corrected
    correction: The length formula lacks a square on the left, $|u\times v|^2 = |u|^2|v|^2\sin^2\Theta$ (for u = (1, 0, 0), v = (1, 2, 0) the printed form reads 2 = 4). The orthogonality is right.
    tests:
      - tests/numerical/test_wedge.py::test_cross_length_identity_needs_the_square
      - tests/numerical/test_wedge.py::test_cross_nd_orthogonal_multilinear_alternating_oriented
    section: Errata
  - id: ii-8-wedge-sandwich
    page: 86
    source: gem
    claim: "u (u ^ v) u^t = v (u ^ v) v^t = 0 and u (u ^ v) v^t = (u . u)(v . v) - (u . v)^2 = |u|^2 |v|^2 sin^2(angle)."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_identities_in_n_dimensions
    section: The gem's claims, checked
  - id: ii-8-wedge-norm
    page: 86
    source: gem
    claim: "With |M|^2 = (1/2) sum_ij M_ij^2, |u ^ v|^2 = (u . u)(v . v) - (u . v)^2 = |u|^2 |v|^2 sin^2(angle)."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_identities_in_n_dimensions
      - tests/numerical/test_wedge.py::test_wedge_entries_are_the_bivector_components_exactly
    section: The gem's claims, checked
  - id: ii-8-triple-cross
    page: 86
    source: gem
    claim: (u x v) x w = (w . u) v - (w . v) u.
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_3d_identities_of_the_gem
    section: The gem's claims, checked
  - id: ii-8-eq1
    page: 86
    source: gem
    claim: "Eq. (1): w (u ^ v) = (w . u) v - (w . v) u (row vectors)."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_identities_in_n_dimensions
      - tests/numerical/test_wedge.py::test_3d_identities_of_the_gem
    section: The gem's claims, checked
  - id: ii-8-perpendicular-test
    page: 86
    source: gem
    claim: "w x (u x v) = 0 iff w is perpendicular to u and v; likewise w (u ^ v) = 0 iff w . u = w . v = 0, in any dimension."
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_plane_normal_test_recognises_normals
    section: The gem's claims, checked
  - id: ii-8-wedge-3d-entries
    page: 87
    source: gem
    claim: In three dimensions u ^ v is the printed antisymmetric matrix, and its entries are, up to sign, the components of u x v.
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_wedge_and_cross_nd_reproduce_numpy_cross_with_the_right_sign
      - tests/numerical/test_wedge.py::test_wedge_entries_are_the_bivector_components_exactly
    section: The gem's claims, checked
  - id: ii-8-mirror
    page: 87
    source: gem
    claim: For the mirror M in the plane of u and v, (uM) x (vM) = u x v while (u x v) M = -u x v, so the cross product does not transform as a vector but more like a tensor.
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_mirror_flips_the_cross_product_but_not_the_wedge
      - tests/numerical/test_wedge.py::test_rotation_equivariance_and_reflection_sign
    section: The gem's claims, checked
  - id: ii-8-count
    page: "87-88"
    source: gem
    claim: An antisymmetric n x n matrix has n(n - 1)/2 independent entries (six in four dimensions), which equals n only for n = 0 and n = 3.
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_independent_entries_equal_n_only_for_0_and_3
      - tests/numerical/test_wedge.py::test_wedge_entries_are_the_bivector_components_exactly
    section: The gem's claims, checked
  - id: ii-8-four-d-normals
    page: 84
    source: gem
    claim: In four dimensions the vectors normal to a plane form a whole plane, so no single vector can be "the" cross product of two vectors; the n-1-vector generalisation (not in the gem) is orthogonal to its arguments with length the Gram volume.
    status: confirmed
    tests:
      - tests/numerical/test_wedge.py::test_plane_normal_test_recognises_normals
      - tests/numerical/test_wedge.py::test_cross_nd_orthogonal_multilinear_alternating_oriented
      - tests/numerical/test_wedge.py::test_cross_nd_equals_exact_cofactor_determinants_and_gram_volume
    section: The generalised cross product
