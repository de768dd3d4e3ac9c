# Command-line behaviour: exit codes and messages on bad input.
add_test(NAME cli_errors COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh $<TARGET_FILE:meniscus>)
set_tests_properties(cli_errors PROPERTIES LABELS "regression")
# Failing writes: not creatable, not writable, failing in the middle of a run.
add_test(NAME cli_faults COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_faults.sh $<TARGET_FILE:meniscus>)
set_tests_properties(cli_faults PROPERTIES LABELS "regression")
