# finite-element tests (issue 4). All short: the whole fem suite runs in well under 3 minutes.
meniscus_add_gtest(fem_materials LABELS unit SOURCES test_fem_materials.cc LIBS fem)
deal_ii_setup_target(fem_materials)
meniscus_add_gtest(fem_anderson LABELS unit SOURCES test_fem_anderson.cc LIBS fem)
deal_ii_setup_target(fem_anderson)
meniscus_add_gtest(fem_approximate LABELS unit SOURCES test_fem_approximate.cc LIBS fem)
deal_ii_setup_target(fem_approximate)
meniscus_add_gtest(fem_elastic LABELS unit SOURCES test_fem_elastic.cc LIBS fem)
deal_ii_setup_target(fem_elastic)
meniscus_add_gtest(fem_plastic LABELS regression SOURCES test_fem_plastic.cc LIBS fem)
deal_ii_setup_target(fem_plastic)
# On one rank as a plain test, and on two ranks, where it compares the distributed solution with
# the one each rank computes alone, and repartitions a footing by a contrast of point costs.
meniscus_add_gtest(fem_parallel LABELS unit SOURCES test_fem_parallel.cc LIBS fem)
deal_ii_setup_target(fem_parallel)
add_test(NAME fem_parallel_2_ranks
         COMMAND mpiexec --allow-run-as-root --oversubscribe -np 2 $<TARGET_FILE:fem_parallel>)
# A rank left waiting in a collective call (a failure seen by one rank only) hangs: fail fast.
set_tests_properties(fem_parallel_2_ranks PROPERTIES LABELS mpi TIMEOUT 300)
# The scheduler of the material updates on several threads per rank (fem/concurrent_jobs.h).
meniscus_add_gtest(fem_concurrent_jobs LABELS unit SOURCES test_fem_concurrent_jobs.cc LIBS fem)
deal_ii_setup_target(fem_concurrent_jobs)
