# A project: its spec, the generation loop's scheduling and the results folder. No simulation.
add_library(ero_project
  project_spec.cpp
  project.cpp
  project_checkpoint.cpp
  results_writer.cpp
  morphology.cpp
  robustness_file.cpp)
target_include_directories(ero_project PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_project
  PUBLIC ero_spec ero_neat ero_evaluation ero_proto ero_status
  PRIVATE ero_io ero_genome ero_random ero_warnings fmt::fmt)
