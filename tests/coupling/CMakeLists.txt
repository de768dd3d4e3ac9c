# Coupling tests: the DEM material point behind the finite-element contract.
meniscus_add_gtest(coupling_dem_point LABELS unit SOURCES test_dem_material_point.cc LIBS coupling)
deal_ii_setup_target(coupling_dem_point)
add_test(NAME coupled_biaxial_tiny
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_biaxial.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_biaxial_tiny PROPERTIES LABELS "regression")
add_test(NAME coupled_update_time_step
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_update_dt.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_update_time_step PROPERTIES LABELS "regression")
add_test(NAME coupled_wetting_stage
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_wetting.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_wetting_stage PROPERTIES LABELS "regression")
add_test(NAME coupled_footing
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_footing.sh $<TARGET_FILE:meniscus>)
set_tests_properties(coupled_footing PROPERTIES LABELS "regression")
add_test(NAME coupled_cut
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_cut.sh $<TARGET_FILE:meniscus>)
set_tests_properties(coupled_cut PROPERTIES LABELS "regression")
add_test(NAME coupled_restart
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_restart.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_restart PROPERTIES LABELS "regression")
add_test(NAME coupled_1_vs_2_ranks
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_ranks.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_1_vs_2_ranks PROPERTIES LABELS "mpi")
# Checkpoint faults (issue 8): kill -9 and restart, damaged/truncated/foreign-version
# checkpoints, failing writes.
foreach(t coupled_kill_restart coupled_checkpoint_fallback coupled_write_faults)
  add_test(NAME ${t}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE:meniscus>
                   ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
  set_tests_properties(${t} PROPERTIES LABELS "regression")
endforeach()
# Cost-based repartitioning with cell-state migration: 1 vs 2 ranks, restart after a repartition.
add_test(NAME coupled_balance_ranks
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_balance_ranks.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
# about 20 s on 2 cores since its case converges in its 3 steps (it took 2 minutes, under the
# long label, while it cut back and then failed): in CI
set_tests_properties(coupled_balance_ranks PROPERTIES LABELS "mpi" TIMEOUT 600)
# Balancing by DEM work repeats itself: two identical 2-rank runs, bitwise (about 70 s).
add_test(NAME coupled_balance_repeat
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_balance_repeat.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_balance_repeat PROPERTIES LABELS "mpi" TIMEOUT 600)
# A coupled problem in the cells' elastic range against the FEM with their measured tangent.
meniscus_add_gtest(coupled_elastic_range LABELS unit SOURCES test_coupled_elastic.cc LIBS coupling)
deal_ii_setup_target(coupled_elastic_range)
add_test(NAME coupled_output
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_output.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_output PROPERTIES LABELS "regression")
# Material updates on two threads of one rank against one thread: bitwise the same history.
add_test(NAME coupled_material_threads
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/coupled_threads.sh $<TARGET_FILE:meniscus>
                 ${CMAKE_CURRENT_SOURCE_DIR}/tiny_biaxial.prm)
set_tests_properties(coupled_material_threads PROPERTIES LABELS "regression")
