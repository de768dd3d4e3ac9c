# coupling/: joins dem/ and fem/ (DEM material points), and the `meniscus` executable.
add_executable(meniscus
  app/main.cc
  app/commands.cc
  app/output.cc
  app/dem_parameters.cc
  app/rve_command.cc
  app/bvp_command.cc
  app/shear_box_command.cc)
target_include_directories(meniscus PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(meniscus dem fem)
target_compile_definitions(meniscus PRIVATE
  MENISCUS_VERSION="${PROJECT_VERSION}"
  MENISCUS_GIT_REVISION="${MENISCUS_GIT_REVISION}")
deal_ii_setup_target(meniscus)
