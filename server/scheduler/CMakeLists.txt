# The scheduler: projects, tasks, leases, workers, statistics. Shared by ero-server and `ero run`.
add_library(ero_scheduler
  scheduler.cpp
  scheduler_leases.cpp
  scheduler_take.cpp
  scheduler_generations.cpp
  scheduler_time.cpp
  scheduler_checks.cpp
  task_table.cpp
  worker_registry.cpp
  lease_policy.cpp
  replay_jobs.cpp
  result_check.cpp
  task_order.cpp)
target_include_directories(ero_scheduler PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_scheduler
  PUBLIC ero_project ero_proto ero_status
  PRIVATE ero_rpc ero_warnings fmt::fmt)
