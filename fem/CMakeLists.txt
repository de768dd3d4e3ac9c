# fem/: the deal.II quasi-static solver. Knows nothing of DEM.
add_library(fem STATIC placeholder.cc)
target_include_directories(fem PUBLIC ${PROJECT_SOURCE_DIR})
deal_ii_setup_target(fem)
