# Command-line behaviour: exit codes and messages on bad input.
add_test(NAME cli_errors COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh $<TARGET_FILE:meniscus>)
set_tests_properties(cli_errors PROPERTIES LABELS "regression")
# Failing writes: not creatable, not writable, failing in the middle of a run.
add_test(NAME cli_faults COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_faults.sh $<TARGET_FILE:meniscus>)
set_tests_properties(cli_faults PROPERTIES LABELS "regression")
# The built-in RVE examples, reduced to 100 grains: each runs and writes a complete history.
add_test(NAME rve_examples COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rve_examples.sh $<TARGET_FILE:meniscus>
                                   ${PROJECT_SOURCE_DIR}/examples)
set_tests_properties(rve_examples PROPERTIES LABELS "regression")
# Every shipped parameter file reads without error ('--check'), and a misspelt entry does not.
add_test(NAME examples_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/examples_check.sh $<TARGET_FILE:meniscus>
                                     ${PROJECT_SOURCE_DIR})
set_tests_properties(examples_check PROPERTIES LABELS "regression")
# summary.json's eq. 5 measures against an independent evaluation from the run's history.
add_test(NAME rve_micromechanics COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rve_micromechanics.sh $<TARGET_FILE:meniscus>)
set_tests_properties(rve_micromechanics PROPERTIES LABELS "regression")
# meniscus shear-box end to end on a reduced examples/shear_box/quick.prm (400 grains, 1 mm).
add_test(NAME shear_box_run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shear_box_run.sh $<TARGET_FILE:meniscus>
                                    ${PROJECT_SOURCE_DIR}/examples/shear_box/quick.prm)
set_tests_properties(shear_box_run PROPERTIES LABELS "regression")
