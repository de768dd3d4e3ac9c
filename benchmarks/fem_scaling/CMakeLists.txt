# FEM scaling benchmark (needs deal.II). Included from benchmarks/CMakeLists.txt with
#   if(MENISCUS_WITH_DEALII) add_subdirectory(fem_scaling) endif()
add_executable(bench_fem_scaling fem_scaling.cc)
target_link_libraries(bench_fem_scaling fem)
deal_ii_setup_target(bench_fem_scaling)
