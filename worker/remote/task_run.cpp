#include "worker/remote/task_run.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "common/evaluation/evaluation_result.h"
#include "common/rpc/task_codec.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/replay_recorder.h"

namespace ero {
namespace {

void CrashIfPoison(const v1::Task& task) {
  static const char* poison = std::getenv("ERO_FAULT_CRASH_TASK");
  if (!poison) return;
  unsigned generation = 0, individual = 0;
  if (std::sscanf(poison, "%u:%u", &generation, &individual) == 2 &&
      task.generation() == generation && task.individual() == individual) {
    spdlog::critical("ERO_FAULT_CRASH_TASK: crashing on task {} (generation {}, individual {})",
                     task.task_id(), generation, individual);
    spdlog::default_logger()->flush();
    std::abort();
  }
}

}  // namespace

v1::TaskResult RunTask(const v1::Task& task, const std::atomic<bool>* stop) {
  CrashIfPoison(task);
  const auto start = std::chrono::steady_clock::now();
  EvaluationResult result;
  std::optional<v1::Replay> replay;
  StatusOr<DecodedTask> decoded = DecodeTask(task);
  if (decoded.ok() && decoded->replay_steps_per_frame > 0) {
    replay = RecordTest(decoded->genome, decoded->options, decoded->seed,
                        decoded->replay_steps_per_frame, "", &result);
  } else if (decoded.ok()) {
    result = Evaluate(decoded->genome, decoded->options, decoded->seed, nullptr, stop);
  } else {
    // A task this worker cannot read scores as invalid, with the reason.
    spdlog::error("{}", decoded.status().message());
    result.stop_reason = StopReason::kInvalid;
    result.stop_detail = std::string(decoded.status().message());
  }
  v1::TaskResult r;
  r.set_task_id(task.task_id());
  *r.mutable_result() = ToProto(result);
  const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - start;
  r.set_wall_seconds(wall.count());
  if (replay) *r.mutable_replay() = *std::move(replay);
  return r;
}

}  // namespace ero
