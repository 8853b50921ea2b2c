// A task on the wire (ero.v1.Task): what the server's scheduler leased, encoded for a worker,
// and decoded and checked there. Also the protocol version both sides must share, and the
// check that a received message carries no field this build does not know.
#pragma once

#include <cstdint>
#include <string>

#include <google/protobuf/message.h>

#include "common/evaluation/evaluation_options.h"
#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "common/status/status.h"
#include "ero/v1/service.pb.h"

namespace ero {

// Bumped whenever a message changes incompatibly; a worker of another version is refused.
// 2: a task's genome in its packed form (Task.packed_genome), which a worker of 1 cannot read.
inline constexpr std::uint32_t kProtocolVersion = 2;
// The most tasks one lease call may ask for (a worker with more threads asks for this many).
inline constexpr int kMaxTasksPerLease = 256;
// The largest message server, workers and clients send or accept.
inline constexpr int kMaxMessageBytes = 64 << 20;

struct DecodedTask {
  std::uint64_t task_id = 0;
  Genome genome;
  EvaluationOptions options;
  EvaluationSeed seed;
  int replay_steps_per_frame = 0;  // > 0: a replay task (record the test, a frame every so many steps)
};

// A task's evaluation settings as it carries them: the complete spec with its one environment.
// The server encodes them once per project and environment (EncodeTask copies the message,
// EncodeTaskBorrowing points at it).
v1::EvaluationSpec EncodeEvaluation(const EvaluationOptions& options);

v1::Task EncodeTask(std::uint64_t task_id, std::uint64_t project_id, int generation,
                    int individual, int environment, const Genome& genome,
                    const v1::EvaluationSpec& evaluation, EvaluationSeed seed,
                    int replay_steps_per_frame = 0);
// The genome goes in its packed form (Task.packed_genome, common/genome/genome_packed.h).
// ... written into `t` (empty), with the settings borrowed, not copied, when `t` lives on an
// arena (the server's lease responses): `evaluation` must then outlive the arena (the lease
// responses keep it alive on it). Without an arena it is copied. The bytes on the wire are the
// same either way.
void EncodeTaskBorrowing(v1::Task& t, std::uint64_t task_id, std::uint64_t project_id,
                         int generation, int individual, int environment, const Genome& genome,
                         const v1::EvaluationSpec& evaluation, EvaluationSeed seed,
                         int replay_steps_per_frame = 0);
v1::Task EncodeTask(std::uint64_t task_id, std::uint64_t project_id, int generation,
                    int individual, int environment, const Genome& genome,
                    const EvaluationOptions& options, EvaluationSeed seed,
                    int replay_steps_per_frame = 0);

// The genome limits a worker checks tasks against: the widest a project may set.
GenomeLimits WireLimits();

// The genome is read from packed_genome when it is set, else from genome. InvalidArgument
// naming the field (or the packed genome's byte) for a malformed genome, settings out of range,
// other than one environment, or a replay frame step out of [0, 60].
StatusOr<DecodedTask> DecodeTask(const v1::Task& task);

// The path of the first field of `message` (or of a message inside it) that this build does
// not know — a newer peer's — or empty when there is none.
std::string UnknownFieldPath(const google::protobuf::Message& message);

}  // namespace ero
