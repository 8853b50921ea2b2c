# What the server, the workers and the client share about the wire: status codes, the task
# codec, the protocol version.
add_library(ero_rpc task_codec.cpp auth.cpp project_state.cpp version.cpp locks.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cpp)
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS "ERO_VERSION=\"${PROJECT_VERSION}\"")
# The git commit in `--version`, found again at every build (cmake/git_commit.cmake).
set(ERO_GIT_COMMIT "" CACHE STRING "The commit --version names where the tree has no .git")
add_custom_target(ero_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DCOMMIT=${ERO_GIT_COMMIT}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/git_commit.cpp
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cpp
  COMMENT "git commit for --version")
target_include_directories(ero_rpc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_rpc
  PUBLIC ero_proto ero_evaluation ero_genome ero_status gRPC::grpc++ absl::synchronization
  PRIVATE ero_io ero_warnings fmt::fmt)
add_dependencies(ero_rpc ero_git_commit)
