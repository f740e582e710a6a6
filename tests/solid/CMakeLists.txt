# Tests of lbfea::solid: unit (elements, meshes, Gmsh reader, integrator, body frame), validation
# (analytic shell, plate and breathing results at small sizes), integration (lbfea-solid on cases).
lbfea_add_test(solid_unit_tests
  SOURCES test_elements.cpp test_mesh.cpp test_dynamics.cpp test_body_frame_loads.cpp test_solver.cpp
          test_surface_diagnostics.cpp test_coupled_rooms.cpp test_contact_loads.cpp test_bulk_stress.cpp
          test_growth_guard.cpp test_boundary_conditions.cpp test_corotation.cpp
  LIBS lbfea::solid LABELS unit TIMEOUT 120)
lbfea_add_test(solid_packing_tests
  SOURCES test_packing.cpp
  LIBS lbfea::solid LABELS unit TIMEOUT 300)
lbfea_add_test(solid_validation_tests
  SOURCES test_validation.cpp
  LIBS lbfea::solid LABELS validation TIMEOUT 300)
lbfea_add_test(solid_integration_tests
  SOURCES test_integration.cpp
  LIBS nlohmann_json::nlohmann_json LABELS integration TIMEOUT 300)
add_dependencies(solid_integration_tests lbfea-solid)
