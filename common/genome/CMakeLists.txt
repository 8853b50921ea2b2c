# The genotype model (2.2.1, 2.2.2), its validation, and its proto/JSON forms.
add_library(ero_genome
  genome.cpp
  genome_validation.cpp
  genome_proto.cpp
  genome_packed.cpp
  genome_io.cpp)
target_include_directories(ero_genome PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_genome
  PUBLIC ero_status ero_proto Eigen3::Eigen
  PRIVATE ero_io
  PRIVATE ero_warnings fmt::fmt)
