# Test suite. Labels: unit, regression, mpi, long (CI skips long).
find_package(GTest REQUIRED)

# meniscus_add_gtest(name LABELS ... SOURCES ... LIBS ...)
function(meniscus_add_gtest name)
  cmake_parse_arguments(T "" "" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
endfunction()

add_subdirectory(dem)
if(MENISCUS_WITH_DEALII)
  add_subdirectory(cli)
  add_subdirectory(fem)
  add_subdirectory(coupling)
endif()
