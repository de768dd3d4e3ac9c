cmake_minimum_required(VERSION 3.18)

# Release unless the user says otherwise: every figure we publish is a Release figure.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

project(Meniscus VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MENISCUS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MENISCUS_NATIVE "Tune for the build machine (-march=native)" ON)
option(MENISCUS_WITH_DEALII "Build the fem/, coupling/ libraries and the meniscus executable" ON)

if(MENISCUS_SANITIZE)
  add_compile_options(-g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MENISCUS_NATIVE AND NOT MENISCUS_SANITIZE)
  add_compile_options(-march=native)
endif()
add_compile_options(-Wall -Wextra)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_subdirectory(dem)

if(MENISCUS_WITH_DEALII)
  find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} $ENV{DEAL_II_DIR})
  add_subdirectory(fem)
  add_subdirectory(coupling)
endif()

enable_testing()
add_subdirectory(tests)
add_subdirectory(benchmarks)
