# The evolution core (2.4, Appendix A): genetic operators, speciation, the generation loop.
add_library(ero_neat
  network_operators.cpp
  creature_operators.cpp
  compatibility.cpp
  speciation.cpp
  brood.cpp
  evolution.cpp)
target_include_directories(ero_neat PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_neat
  PUBLIC ero_genome ero_phenotype ero_random Threads::Threads
  PRIVATE ero_warnings)
