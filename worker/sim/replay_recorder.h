// Records a replay (ero.v1.Replay, docs/replay.md) of the test it observes: the phenotype's
// boxes as built, the environment's fixed geometry, the pose of every part every
// `steps_per_frame` steps and at the last step, and the centre of mass. The recording only
// reads the simulation, so a recorded test ends exactly where the same test unrecorded does.
//
// One recorder observes one test; it is used from the thread that runs it.
#pragma once

#include <string>

#include "common/evaluation/evaluation_result.h"
#include "ero/v1/replay.pb.h"
#include "worker/sim/evaluation.h"

namespace ero {

class ReplayRecorder : public StepObserver {
 public:
  // Frames every `steps_per_frame` steps (>= 1; 2 gives 30 frames a second at 60 Hz).
  explicit ReplayRecorder(int steps_per_frame = 2);

  void OnStep(const Simulation& simulation) override;

  // The recording with the test's result attached. An invalid creature, never simulated, gives
  // a replay without parts or frames (its result says why).
  v1::Replay Finish(const EvaluationResult& result, const std::string& title);

 private:
  void Start(const Simulation& simulation);
  void Commit();

  int steps_per_frame_;
  v1::Replay replay_;
  bool started_ = false;
  int committed_step_ = -1;  // the step of the last frame kept
  // The latest step seen, kept until it is a frame or the test ends.
  int pending_step_ = -1;
  float pending_time_ = 0.0f;
  std::vector<float> pending_poses_;
  float pending_com_[3] = {0.0f, 0.0f, 0.0f};
};

// `genome` evaluated as Evaluate does, its test recorded every `steps_per_frame` steps, titled
// `title`, with the environment's name; `result` receives the evaluation's result when given.
v1::Replay RecordTest(const Genome& genome, const EvaluationOptions& options, EvaluationSeed seed,
                      int steps_per_frame, const std::string& title,
                      EvaluationResult* result = nullptr);

}  // namespace ero
