# libFuzzer targets of Meniscus' own readers. A separate project, built with clang by
# fuzz/run.sh (the normal gcc build never sees it):
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
# dem/ is compiled again here with the fuzzer's coverage instrumentation, AddressSanitizer and
# UndefinedBehaviorSanitizer (any report aborts, so libFuzzer saves the input).
cmake_minimum_required(VERSION 3.18)
project(MeniscusFuzz LANGUAGES CXX)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "fuzz/ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
  set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g0") # quick to build; the sanitizers, not speed, matter here
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_library(dem_fuzz STATIC
  ${root}/dem/cell.cc ${root}/dem/cell_io.cc ${root}/dem/control.cc ${root}/dem/io.cc
  ${root}/dem/packing.cc ${root}/dem/program.cc ${root}/dem/vtk.cc)
target_include_directories(dem_fuzz PUBLIC ${root})
target_link_libraries(dem_fuzz PUBLIC Eigen3::Eigen)
target_compile_options(dem_fuzz PUBLIC ${sanitize} -fsanitize=fuzzer-no-link)
target_link_options(dem_fuzz PUBLIC ${sanitize})
foreach(t cell_state sphere_list text_lists)
  add_executable(fuzz_${t} fuzz_${t}.cc)
  target_link_libraries(fuzz_${t} PRIVATE dem_fuzz)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
