# The settings and results of one fitness evaluation: plain values, no simulation.
add_library(ero_evaluation evaluation_options.cpp evaluation_result.cpp evaluation_spec.cpp)
target_include_directories(ero_evaluation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_evaluation
  PUBLIC ero_phenotype ero_math ero_status ero_proto Eigen3::Eigen
  PRIVATE ero_genome ero_io ero_spec ero_warnings fmt::fmt)
