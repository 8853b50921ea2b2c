# One creature in an ODE world (2.2.4): bodies, joints, water drag, watchdog, evaluation.
add_library(ero_sim
  ode_runtime.cpp
  drag.cpp
  watchdog.cpp
  gait.cpp
  integration_check.cpp
  simulation.cpp
  simulation_joints.cpp
  evaluation.cpp
  replay_recorder.cpp)
target_include_directories(ero_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_sim
  PUBLIC ero_evaluation ero_control ero_phenotype ero_genome ero_proto PkgConfig::ODE Eigen3::Eigen
  PRIVATE ero_warnings ero_random ero_math fmt::fmt)
