# Robustness campaign (issue 8): hard numerical cases of the DEM engine. One program, two ctest
# entries: the CI set and the long set (label `long`, skipped by CI).
meniscus_add_gtest(robustness_hard_cases LABELS regression SOURCES test_hard_cases.cc LIBS dem)
set_tests_properties(robustness_hard_cases PROPERTIES ENVIRONMENT "GTEST_FILTER=HardCases.*")
add_test(NAME robustness_hard_cases_long COMMAND robustness_hard_cases --gtest_filter=HardCasesLong.*)
set_tests_properties(robustness_hard_cases_long PROPERTIES LABELS "long")
# Every fuzzing seed and every crash input found by fuzz/run.sh, replayed in the normal build.
meniscus_add_gtest(robustness_corpus LABELS regression SOURCES test_corpus.cc LIBS dem)
target_compile_definitions(robustness_corpus PRIVATE MENISCUS_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/corpus")
