chapter: I.5
title: Compact isocontours from sampled data
pages: "23-28"
tests:
  - tests/image/test_compact.py
benchmarks: [bench_compact]
claims:
  - id: i-5-size-half
    page: 23
    source: gem
    claim: Compact Cubes typically reduces the size of an isocontour representation by about 50 %.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_reduction_is_40_to_60_percent_and_shapes_improve
    section: Fewer and better triangles
  - id: i-5-triangles-40-60
    page: 27
    source: gem
    claim: In practice the method reduces the number of triangles by 40 % to 60 %.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_reduction_is_40_to_60_percent_and_shapes_improve
    section: Fewer and better triangles
  - id: i-5-bad-triangles-half
    page: 24
    source: gem
    claim: Tiny triangles (the surface near a grid point) and narrow ones (near a grid edge) can be up to 50 % of the triangles of an edge-interpolated mesh.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_tiny_and_narrow_triangles_are_a_large_share_and_all_collapse
    section: Fewer and better triangles
  - id: i-5-shape-improved
    page: 27
    source: gem
    claim: The shape of the remaining triangles is measurably improved (no narrow elements).
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_reduction_is_40_to_60_percent_and_shapes_improve
    section: Fewer and better triangles
  - id: i-5-tie-rule
    page: 25
    source: gem
    claim: A vertex at the midpoint of an edge may be given to either endpoint, as long as every cube sharing the edge makes the same choice.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_satellites_are_nearest_endpoints_with_a_consistent_tie_rule
    section: The maths
  - id: i-5-collapse-rule
    page: 26
    source: gem
    claim: Triangles with three distinct satellite grid points become triangles of those points; the small triangles around a chopped-off grid point collapse to it and narrow ones collapse to edges.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_collapse_faces_keeps_exactly_the_triangles_with_three_distinct_grid_points
      - tests/image/test_compact.py::test_matches_the_pseudo_code_model
    section: The maths
  - id: i-5-continuity
    page: 26
    source: gem
    claim: If the original surface mesh is continuous, the mesh produced by the first step is continuous too.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_closed_surfaces_stay_closed_manifolds_of_the_same_topology
      - tests/image/test_compact.py::test_compact_squares_on_circles_and_a_figure_eight
    section: The maths
  - id: i-5-near-contour
    page: 26
    source: gem
    claim: The displaced grid points lie on or near the original isocontour, so the new approximation diverges only slightly from it.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_sphere_hausdorff_distance_and_area
      - tests/image/test_compact.py::test_moved_points_lie_near_the_contour
    section: Closeness to the surface
  - id: i-5-fused-sheets
    page: 28
    source: gem
    claim: Two disjoint sheets of the contour passing near a common grid point may be fused at that grid point.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_two_sheets_near_one_grid_point_are_fused
      - tests/image/test_compact.py::test_compact_squares_on_circles_and_a_figure_eight
    section: Two sheets fuse at a grid point
  - id: i-5-boundary
    page: 28
    source: gem
    claim: The boundary of the final contour may not lie on the boundary of the defining cubic mesh.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_boundary_of_an_open_surface_leaves_the_grid_boundary
    section: The boundary leaves the box
  - id: i-5-mc-cracks
    page: 24
    source: gem
    claim: Marching Cubes does not guarantee a continuous contour, since adjacent cubes sharing an ambiguous face may divide it differently.
    status: confirmed
    tests:
      - tests/image/test_compact.py::test_the_1987_table_cracks_on_an_ambiguous_face_and_skimage_does_not
      - tests/image/test_compact.py::test_skimage_marching_cubes_leaves_no_cracks_even_on_noise
    section: Cracks of the 1987 table
  - id: i-5-femur
    page: 27
    source: gem
    claim: On CT data of a human femur (Figure 4) Compact Cubes reduces the triangle count and measurably improves the triangles' shape.
    status: not-checkable
    why: The CT data and the figure are not available; the same measurements are made on four analytic surfaces instead.
  - id: i-5-lorensen-spelling
    page: 24
    source: gem
    claim: The Marching Cubes algorithm is by "Lorenson and Cline (1987)".
    status: corrected
    correction: The first author is William E. Lorensen (SIGGRAPH 1987); likewise the cited polygonizer is by Wyvill, McPheeters and Wyvill (1986), not "Wyvil".
    tests:
      - tests/image/test_compact.py::test_the_marching_cubes_reference_is_spelled_lorensen
    section: Errata
