#include "common/rpc/task_codec.h"

#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/reflection.h>
#include <google/protobuf/unknown_field_set.h>

#include "common/evaluation/evaluation_spec.h"
#include "common/genome/genome_packed.h"
#include "common/genome/genome_proto.h"

namespace ero {

v1::EvaluationSpec EncodeEvaluation(const EvaluationOptions& options) {
  EvaluationPlan plan;
  plan.base = options;
  plan.environments = {options.environment};
  return SpecFromEvaluation(plan);
}

v1::Task EncodeTask(std::uint64_t task_id, std::uint64_t project_id, int generation,
                    int individual, int environment, const Genome& genome,
                    const EvaluationOptions& options, EvaluationSeed seed,
                    int replay_steps_per_frame) {
  return EncodeTask(task_id, project_id, generation, individual, environment, genome,
                    EncodeEvaluation(options), seed, replay_steps_per_frame);
}

v1::Task EncodeTask(std::uint64_t task_id, std::uint64_t project_id, int generation,
                    int individual, int environment, const Genome& genome,
                    const v1::EvaluationSpec& evaluation, EvaluationSeed seed,
                    int replay_steps_per_frame) {
  v1::Task t;  // (off an arena: the settings are copied)
  EncodeTaskBorrowing(t, task_id, project_id, generation, individual, environment, genome,
                      evaluation, seed, replay_steps_per_frame);
  return t;
}

namespace {

// Everything but the genome and the settings.
void EncodeTaskFields(v1::Task& t, std::uint64_t task_id, std::uint64_t project_id,
                      int generation, int individual, int environment, EvaluationSeed seed,
                      int replay_steps_per_frame) {
  t.set_task_id(task_id);
  t.set_project_id(project_id);
  t.set_generation(static_cast<std::uint32_t>(generation));
  t.set_individual(static_cast<std::uint32_t>(individual));
  t.set_environment(static_cast<std::uint32_t>(environment));
  t.set_physics_seed(seed.physics);
  t.set_learning_seed(seed.learning);
  t.set_replay_steps_per_frame(static_cast<std::uint32_t>(replay_steps_per_frame));
}

}  // namespace

void EncodeTaskBorrowing(v1::Task& t, std::uint64_t task_id, std::uint64_t project_id,
                         int generation, int individual, int environment, const Genome& genome,
                         const v1::EvaluationSpec& evaluation, EvaluationSeed seed,
                         int replay_steps_per_frame) {
  EncodeTaskFields(t, task_id, project_id, generation, individual, environment, seed,
                   replay_steps_per_frame);
  PackGenome(genome, *t.mutable_packed_genome());
  if (t.GetArena() == nullptr) {  // a message off an arena would delete what it was given
    *t.mutable_evaluation() = evaluation;
    return;
  }
  // On an arena no message is destroyed: `t` only points at the settings (protobuf's documented
  // use of unsafe_arena_set_allocated), and never writes to them.
  t.unsafe_arena_set_allocated_evaluation(const_cast<v1::EvaluationSpec*>(&evaluation));
}

GenomeLimits WireLimits() { return WidestGenomeLimits(); }

StatusOr<DecodedTask> DecodeTask(const v1::Task& task) {
  if (task.evaluation().environments_size() != 1) {
    return InvalidArgumentError(fmt::format(
        "task {}: evaluation.environments: exactly one expected, got {}", task.task_id(),
        task.evaluation().environments_size()));
  }
  if (task.replay_steps_per_frame() > 60) {
    return InvalidArgumentError(fmt::format("task {}: replay_steps_per_frame: must be in [0, 60], got {}",
                                            task.task_id(), task.replay_steps_per_frame()));
  }
  StatusOr<EvaluationPlan> plan = EvaluationFromSpec(task.evaluation(), "task.evaluation");
  if (!plan.ok()) return plan.status().WithPrefix(fmt::format("task {}", task.task_id()));
  StatusOr<Genome> genome = task.packed_genome().empty()
                                ? FromProto(task.genome(), WireLimits())
                                : UnpackGenome(task.packed_genome(), WireLimits());
  if (!genome.ok()) return genome.status().WithPrefix(fmt::format("task {}: genome", task.task_id()));
  DecodedTask out;
  out.task_id = task.task_id();
  out.genome = *std::move(genome);
  out.options = plan->For(0);
  out.seed = EvaluationSeed(task.physics_seed(), task.learning_seed());
  out.replay_steps_per_frame = static_cast<int>(task.replay_steps_per_frame());
  return out;
}

namespace {

std::string UnknownIn(const google::protobuf::Message& message, const std::string& path) {
  const google::protobuf::Reflection* reflection = message.GetReflection();
  const google::protobuf::UnknownFieldSet& unknown = reflection->GetUnknownFields(message);
  if (!unknown.empty()) {
    return fmt::format("{}{}field {}", path, path.empty() ? "" : ": ", unknown.field(0).number());
  }
  std::vector<const google::protobuf::FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const google::protobuf::FieldDescriptor* field : fields) {
    if (field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    const std::string name = path.empty() ? field->name() : path + "." + field->name();
    if (field->is_repeated()) {
      for (int i = 0; i < reflection->FieldSize(message, field); ++i) {
        std::string found = UnknownIn(reflection->GetRepeatedMessage(message, field, i),
                                      fmt::format("{}[{}]", name, i));
        if (!found.empty()) return found;
      }
    } else {
      std::string found = UnknownIn(reflection->GetMessage(message, field), name);
      if (!found.empty()) return found;
    }
  }
  return "";
}

}  // namespace

std::string UnknownFieldPath(const google::protobuf::Message& message) {
  return UnknownIn(message, "");
}

}  // namespace ero
