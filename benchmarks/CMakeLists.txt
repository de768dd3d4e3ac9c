# Benchmarks: programs that print their figures and write JSON to benchmarks/results/.
# Run them through benchmarks/run.sh NAME (never as tests).
add_executable(bench_dem_throughput dem_throughput.cc)
target_link_libraries(bench_dem_throughput PRIVATE dem)
add_executable(bench_viscous_limit viscous_limit.cc)
target_link_libraries(bench_viscous_limit PRIVATE dem)
add_executable(bench_seed_table1 seed_table1/campaign.cc)
target_link_libraries(bench_seed_table1 PRIVATE dem)
add_executable(bench_speed_vs_error speed_vs_error/cell_study.cc)
target_link_libraries(bench_speed_vs_error PRIVATE dem)
if(MENISCUS_WITH_DEALII)
  add_subdirectory(fem_scaling)
endif()
