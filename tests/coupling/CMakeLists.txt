# Coupling tests: the DEM material point behind the finite-element contract.
meniscus_add_gtest(coupling_dem_point LABELS unit SOURCES test_dem_material_point.cc LIBS coupling)
deal_ii_setup_target(coupling_dem_point)
