# The DEM engine: Eigen and the standard library only (no finite-element library header may appear here), so
# that it builds in seconds and can be used on its own.
add_library(dem STATIC
  cell.cc
  cell_io.cc
  control.cc
  homogenization.cc
  io.cc
  packing.cc
  program.cc
  shear_box.cc
  vtk.cc)
target_include_directories(dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dem PUBLIC Eigen3::Eigen)
# -fno-math-errno lets sqrt compile to one instruction (no errno branch); results unchanged.
target_compile_options(dem PRIVATE $<$<CONFIG:Release>:-O3> -fno-math-errno -fno-trapping-math -fopenmp-simd)
