# Unit and integration tests: one GoogleTest binary, every TEST registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(ero_tests
  status_test.cpp
  genome_validation_test.cpp
  genome_packed_test.cpp
  genome_io_test.cpp
  anchor_test.cpp
  phenotype_test.cpp
  obb_test.cpp
  validity_test.cpp
  transfer_function_test.cpp
  effector_filter_test.cpp
  controller_test.cpp
  drag_test.cpp
  ode_runtime_test.cpp
  watchdog_test.cpp
  simulation_test.cpp
  gait_test.cpp
  integration_check_test.cpp
  evaluation_test.cpp
  evaluation_spec_test.cpp
  simulate_command_test.cpp
  view_command_test.cpp
  report_command_test.cpp
  replay_recorder_test.cpp
  browser_test.cpp
  dashboard_test.cpp
  network_operators_test.cpp
  creature_operators_test.cpp
  speciation_test.cpp
  brood_test.cpp
  evolution_test.cpp
  project_spec_test.cpp
  project_test.cpp
  run_command_test.cpp
  experiment_command_test.cpp
  statistics_test.cpp
  scheduler_test.cpp
  scheduler_checks_test.cpp
  robustness_file_test.cpp
  state_db_test.cpp
  auth_test.cpp
  rpc_test.cpp
  task_codec_test.cpp
  system_test.cpp
  fault_test.cpp
  include_layers_test.cpp
  lease_policy_test.cpp
  lease_model_test.cpp
  task_table_test.cpp
  source_lint_test.cpp
  spec_defaults_test.cpp
  resume_test.cpp
  exit_code_test.cpp
  spec_names_test.cpp
  proto_json_test.cpp
  tables_test.cpp
  data_dictionary_test.cpp
  readme_test.cpp
  logging_test.cpp
  locks_test.cpp
  cluster_test.cpp)
target_include_directories(ero_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_tests PRIVATE
  ero_lease_model ero_commands ero_dashboard PkgConfig::HTTPLIB ero_server_rpc ero_state ero_rpc ero_scheduler ero_stats ero_project ero_neat ero_sim ero_control ero_phenotype ero_genome ero_io ero_status ero_math ero_random
  GTest::gtest GTest::gtest_main GTest::gmock fmt::fmt Threads::Threads PkgConfig::SQLITE3 ero_warnings)
target_compile_definitions(ero_tests PRIVATE ERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ERO_BIN="$<TARGET_FILE:ero>" ERO_SERVER_BIN="$<TARGET_FILE:ero-server>"
  ERO_WORKER_BIN="$<TARGET_FILE:ero-worker>")
# The system tests start the real binaries.
add_dependencies(ero_tests ero ero-server ero-worker)
gtest_discover_tests(ero_tests DISCOVERY_TIMEOUT 60)

# Server and workers in separate network namespaces (root only; skipped elsewhere).
add_test(NAME NetnsTest.ServerAndTwoWorkersOnSeparateHosts
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_test.sh $<TARGET_FILE:ero> $<TARGET_FILE:ero-server>
          $<TARGET_FILE:ero-worker>)
set_tests_properties(NetnsTest.ServerAndTwoWorkersOnSeparateHosts PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 180)

# deploy/slurm/ on a real one-node Slurm cluster started by the test (root; never skipped).
add_test(NAME SlurmTest.WorkerArrayScancelAndLateWorker
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:ero> $<TARGET_FILE:ero-server>
          $<TARGET_FILE:ero-worker>)
set_tests_properties(SlurmTest.WorkerArrayScancelAndLateWorker PROPERTIES TIMEOUT 400)

# scripts/device_kit.sh's binaries need no library of the machine they go to but glibc's.
add_test(NAME DeviceKitTest.EveryLibraryButGlibcsIsInTheKit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/device_kit_test.sh ${CMAKE_BINARY_DIR})

# docker/ and deploy/kubernetes/ checked without an engine or a cluster (tests/deploy_test.py).
foreach(suite DockerfileTest ComposeTest KubernetesTest SlurmScriptsTest)
  add_test(NAME DeployTest.${suite}
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy_test.py $<TARGET_FILE:ero>
            $<TARGET_FILE:ero-server> $<TARGET_FILE:ero-worker> ${suite})
endforeach()

add_subdirectory(fuzz)
