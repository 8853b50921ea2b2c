# The distributed neural controller (2.2.2): compiled networks, transfer functions, effectors.
add_library(ero_control controller.cpp)
target_include_directories(ero_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_control PUBLIC ero_genome ero_phenotype ero_evaluation PRIVATE ero_warnings)
