# DEM engine tests: closed-form pair laws, periodic-cell invariances, preparation, exact restart.
meniscus_add_gtest(dem_pair_laws LABELS unit SOURCES test_pair_laws.cc LIBS dem)
meniscus_add_gtest(dem_two_grains LABELS unit SOURCES test_two_grains.cc LIBS dem)
meniscus_add_gtest(dem_periodic_cell LABELS unit SOURCES test_periodic_cell.cc LIBS dem)
meniscus_add_gtest(dem_secant_update LABELS unit SOURCES test_secant_update.cc LIBS dem)
meniscus_add_gtest(dem_packing LABELS regression SOURCES test_packing.cc LIBS dem)
meniscus_add_gtest(dem_shear_box LABELS regression SOURCES test_shear_box.cc LIBS dem)
meniscus_add_gtest(dem_cyclic LABELS regression SOURCES test_cyclic.cc LIBS dem)
meniscus_add_gtest(dem_replication LABELS unit SOURCES test_replication.cc LIBS dem)
