# coupling/: joins dem/ and fem/ (DEM material points), and the `meniscus` executable.
add_library(coupling STATIC dem_material_point.cc)
target_include_directories(coupling PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(coupling dem fem)
deal_ii_setup_target(coupling)

add_executable(meniscus
  app/main.cc
  app/commands.cc
  app/output.cc
  app/dem_parameters.cc
  app/rve_command.cc
  app/bvp_command.cc
  app/dem_cells.cc
  app/shear_box_command.cc)
target_include_directories(meniscus PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(meniscus coupling dem fem)
target_compile_definitions(meniscus PRIVATE
  MENISCUS_VERSION="${PROJECT_VERSION}"
  MENISCUS_GIT_REVISION="${MENISCUS_GIT_REVISION}")
deal_ii_setup_target(meniscus)
