# fem/: the deal.II quasi-static solver. Knows nothing of DEM.
# The problem class is explicitly instantiated for dim = 2 and 3 in separate units so that the two
# heavy compilations run in parallel and a change in one dimension does not rebuild the other.
add_library(fem STATIC
  anderson.cc
  atomic_file.cc
  materials.cc
  quasi_static_problem_2d.cc
  quasi_static_problem_3d.cc
  quasi_static_problem_output.cc
  boundary_problems.cc
  concurrent_jobs.cc)
target_include_directories(fem PUBLIC ${PROJECT_SOURCE_DIR})
deal_ii_setup_target(fem)
# Material updates on several threads per rank (concurrent_jobs.cc).
find_package(Threads REQUIRED)
target_link_libraries(fem Threads::Threads)
