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
target_compile_definitions(meniscus PRIVATE MENISCUS_VERSION="${PROJECT_VERSION}")
# The revision goes into --version and every summary.json, so that each result can be traced
# to its code; it is taken at every build (cmake/git_revision.cmake), not at configure time.
set(meniscus_revision_source ${CMAKE_CURRENT_BINARY_DIR}/generated/git_revision.cc)
add_custom_target(meniscus_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${meniscus_revision_source}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${meniscus_revision_source}
  COMMENT "git revision of the checkout")
target_sources(meniscus PRIVATE ${meniscus_revision_source})
add_dependencies(meniscus meniscus_git_revision)
deal_ii_setup_target(meniscus)
