# Geometry shared by phenotype construction and the validity test.
add_library(ero_math obb.cpp)
target_include_directories(ero_math PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_math PUBLIC Eigen3::Eigen PRIVATE ero_warnings)
