# Phenotype construction (2.2.1) and the validity test (2.2.5): pure geometry, no ODE.
add_library(ero_phenotype
  anchor.cpp
  phenotype.cpp
  validity.cpp)
target_include_directories(ero_phenotype PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_phenotype
  PUBLIC ero_genome ero_math Eigen3::Eigen
  PRIVATE ero_warnings fmt::fmt)
