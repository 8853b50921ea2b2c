#include "server/project/results_writer.h"

#include <cstdio>
#include <map>

#include <fmt/format.h>

#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/spec/spec_text.h"
#include "server/project/morphology.h"
#include "server/project/project_spec.h"

namespace ero {
namespace {

constexpr const char* kFiles[] = {"spec.txtpb",  "generations.csv",       "individuals.csv",
                                  "species.csv", "final_population.json", "robustness.csv"};

// Removes the files of a run (and those it was writing when stopped) from `folder`.
void RemoveRunFiles(const std::filesystem::path& folder) {
  std::error_code ec;
  for (const char* file : kFiles) {
    std::filesystem::remove(folder / file, ec);
    std::filesystem::remove(folder / (std::string(file) + ".tmp"), ec);
  }
  std::filesystem::remove_all(folder / "best", ec);
}

}  // namespace

bool HoldsOnlyRunLeftovers(const std::filesystem::path& folder) {
  // What Create leaves before the spec is in place: `ero run`'s state, an empty best/, the spec
  // being written. Anything else may be someone's (issue 12).
  std::error_code ec;
  for (const std::filesystem::directory_entry& entry :
       std::filesystem::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (name == kRunStateFolder || name == "spec.txtpb.tmp") continue;
    if (name == "best" && entry.is_directory(ec) && std::filesystem::is_empty(entry.path(), ec)) {
      continue;
    }
    return false;
  }
  return !ec;
}

std::string BestFileName(int generation) { return fmt::format("gen_{:04}.json", generation); }

v1::IndividualRecord ToRecord(const Individual& individual, const IndividualResult& result,
                              int generation) {
  v1::IndividualRecord out;
  out.set_id(individual.id);
  out.set_generation(static_cast<std::uint32_t>(generation));
  for (std::uint64_t parent : individual.parents) {
    if (parent != 0) out.add_parents(parent);
  }
  out.set_species(individual.species);
  out.set_origin(std::string(OriginName(individual.origin)));
  *out.mutable_genome() = ToProto(individual.genome);
  out.set_fitness(result.fitness);
  out.set_seed(result.seed.physics);
  out.set_learning_seed(result.seed.learning);
  out.set_novelty(result.novelty);
  for (const EvaluationResult& e : result.evaluations) *out.add_evaluations() = ToProto(e);
  return out;
}

ResultsWriter::ResultsWriter(std::filesystem::path folder) : folder_(std::move(folder)) {}

StatusOr<std::unique_ptr<ResultsWriter>> ResultsWriter::Create(
    const std::filesystem::path& folder, const v1::ProjectSpec& spec_as_run, bool overwrite) {
  std::error_code ec;
  if (std::filesystem::exists(folder / "spec.txtpb", ec)) {
    if (!overwrite) {
      return FailedPreconditionError(fmt::format(
          "{} already holds a run; choose another --out or pass --overwrite", folder.string()));
    }
    RemoveRunFiles(folder);
  } else if (std::filesystem::is_directory(folder, ec)) {
    // Not a results folder: a run written into it would mix with what is there (issue 12: `--out
    // /` wrote a run into the root). What a run stopped before writing its spec left goes.
    if (!HoldsOnlyRunLeftovers(folder)) {
      return FailedPreconditionError(fmt::format(
          "{} is not empty and holds no run: choose a new or empty --out", folder.string()));
    }
    RemoveRunFiles(folder);
  } else if (std::filesystem::exists(folder, ec) && !std::filesystem::is_directory(folder, ec)) {
    return FailedPreconditionError(fmt::format("{} is a file, not a folder", folder.string()));
  }
  std::filesystem::create_directories(folder / "best", ec);
  if (ec) return FailedPreconditionError(fmt::format("{}: {}", folder.string(), ec.message()));

  std::unique_ptr<ResultsWriter> writer(new ResultsWriter(folder));
  ERO_RETURN_IF_ERROR(WriteTextFileAtomically(folder / "spec.txtpb", SpecToText(spec_as_run)));
  writer->generations_.open(folder / "generations.csv");
  writer->individuals_.open(folder / "individuals.csv");
  writer->species_.open(folder / "species.csv");
  if (!writer->generations_ || !writer->individuals_ || !writer->species_) {
    return FailedPreconditionError(fmt::format("{}: cannot write", folder.string()));
  }
  writer->generations_ << "generation,best_fitness,best_so_far,mean_fitness,best_id,species,"
                          "threshold,evaluations,invalid,watchdog_stops,coverage,selection,"
                          "archive,best_parts,best_driven_joints,best_reflection,best_recursion,"
                          "best_max_turn_rad,best_wave_joints,mean_parts,modal_parts_share,"
                          "rotors,undulating,reflecting,recursing\n";
  writer->individuals_ << "generation,id,parent1,parent2,origin,species,fitness,novelty,"
                          "stop_reason,behaviour_x_m,behaviour_y_m,behaviour_z_m,parts,volume_m3,seed,"
                          "driven_joints,reflection,recursion,max_turn_rad,wave_joints,max_gap_m";
  // With several environments (3.4), each one's fitness and phenotype volume (learning may
  // give each environment its own sizes).
  if (spec_as_run.evaluation().environments_size() > 1) {
    writer->environments_ = spec_as_run.evaluation().environments_size();
    for (const v1::EnvironmentSpec& e : spec_as_run.evaluation().environments()) {
      writer->individuals_ << ",fitness_" << e.name() << ",volume_m3_" << e.name();
    }
  }
  writer->individuals_ << "\n";
  writer->species_ << "generation,species,size,age,stagnation,mean_fitness,best_fitness,"
                      "species_fitness,offspring\n";
  writer->generations_.flush();
  writer->individuals_.flush();
  writer->species_.flush();
  writer->NoteWritten();
  return writer;
}

StatusOr<std::unique_ptr<ResultsWriter>> ResultsWriter::Resume(
    const std::filesystem::path& folder, const v1::ProjectSpec& spec_as_run, Sizes sizes,
    int next_generation) {
  namespace fs = std::filesystem;
  std::unique_ptr<ResultsWriter> writer(new ResultsWriter(folder));
  writer->environments_ = std::max(1, spec_as_run.evaluation().environments_size());
  const std::pair<const char*, std::uint64_t> files[] = {{"generations.csv", sizes.generations},
                                                         {"individuals.csv", sizes.individuals},
                                                         {"species.csv", sizes.species}};
  for (const auto& [name, size] : files) {
    std::error_code ec;
    const fs::path path = folder / name;
    const std::uintmax_t actual = fs::file_size(path, ec);
    if (ec || actual < size) {
      return DataLossError(fmt::format("{}: {} bytes, the checkpoint recorded {}", path.string(),
                                       ec ? 0 : actual, size));
    }
    fs::resize_file(path, size, ec);
    if (ec) return DataLossError(fmt::format("{}: {}", path.string(), ec.message()));
  }
  std::error_code ec;
  fs::remove(folder / "final_population.json", ec);
  // A file being written when the process was stopped (WriteTextFileAtomically's NAME.tmp).
  for (const fs::path& dir : {folder, folder / "best"}) {
    for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
      if (entry.path().extension() == ".tmp") fs::remove(entry.path(), ec);
    }
  }
  for (const fs::directory_entry& entry : fs::directory_iterator(folder / "best", ec)) {
    const std::string name = entry.path().filename().string();
    int g = -1;
    if (std::sscanf(name.c_str(), "gen_%d.json", &g) == 1 && g >= next_generation) {
      fs::remove(entry.path(), ec);
    } else if (g >= 0) {
      writer->best_written_[g] = entry.file_size(ec);  // as found: checked from now on
    }
  }
  writer->generations_.open(folder / "generations.csv", std::ios::app);
  writer->individuals_.open(folder / "individuals.csv", std::ios::app);
  writer->species_.open(folder / "species.csv", std::ios::app);
  if (!writer->generations_ || !writer->individuals_ || !writer->species_) {
    return FailedPreconditionError(fmt::format("{}: cannot write", folder.string()));
  }
  writer->written_ = sizes;
  return writer;
}

void ResultsWriter::NoteWritten() {
  StatusOr<Sizes> sizes = CurrentSizes();
  if (sizes.ok()) written_ = *sizes;
}

Status ResultsWriter::CheckUntouched() const {
  if (!written_) return Status::Ok();
  ERO_ASSIGN_OR_RETURN(Sizes now, CurrentSizes());
  const std::pair<const char*, std::pair<std::uint64_t, std::uint64_t>> files[] = {
      {"generations.csv", {now.generations, written_->generations}},
      {"individuals.csv", {now.individuals, written_->individuals}},
      {"species.csv", {now.species, written_->species}}};
  for (const auto& [name, sizes] : files) {
    if (sizes.first != sizes.second) {
      return DataLossError(fmt::format(
          "{}: {} bytes, but {} were written: changed by something else while the project "
          "ran, so its results cannot be trusted (the checkpoints are intact)",
          (folder_ / name).string(), sizes.first, sizes.second));
    }
  }
  for (const auto& [generation, size] : best_written_) {
    const std::filesystem::path path = folder_ / "best" / BestFileName(generation);
    std::error_code ec;
    const std::uintmax_t found = std::filesystem::file_size(path, ec);
    if (ec || found != size) {
      return DataLossError(fmt::format(
          "{}: {} while the project ran (it was written with {} bytes), so its results cannot "
          "be trusted (the checkpoints are intact)",
          path.string(), ec ? "removed" : fmt::format("changed to {} bytes", found), size));
    }
  }
  return Status::Ok();
}

Status ResultsWriter::Sync() const {
  for (const char* name : {"generations.csv", "individuals.csv", "species.csv"}) {
    ERO_RETURN_IF_ERROR(SyncPath(folder_ / name, false));
  }
  ERO_RETURN_IF_ERROR(SyncPath(folder_ / "best", true));
  return SyncPath(folder_, true);
}

StatusOr<ResultsWriter::Sizes> ResultsWriter::CurrentSizes() const {
  std::error_code e1, e2, e3;
  Sizes sizes{std::filesystem::file_size(folder_ / "generations.csv", e1),
              std::filesystem::file_size(folder_ / "individuals.csv", e2),
              std::filesystem::file_size(folder_ / "species.csv", e3)};
  if (e1 || e2 || e3) return DataLossError(fmt::format("{}: the CSV files are gone", folder_.string()));
  return sizes;
}

Status ResultsWriter::Write(const GenerationRecord& record, bool last) {
  ERO_RETURN_IF_ERROR(CheckUntouched());
  // All or nothing: a write that fails part way (a full disk) is undone, so that the same
  // generation can be written again later (the server pauses the project; resume does it).
  const std::optional<Sizes> before = written_;
  Status written = Append(record, last);
  if (!written.ok() && before) {
    generations_.close();
    individuals_.close();
    species_.close();
    std::error_code ec;
    std::filesystem::resize_file(folder_ / "generations.csv", before->generations, ec);
    std::filesystem::resize_file(folder_ / "individuals.csv", before->individuals, ec);
    std::filesystem::resize_file(folder_ / "species.csv", before->species, ec);
    std::filesystem::remove(folder_ / "best" / BestFileName(record.generation), ec);
    best_written_.erase(record.generation);
    generations_.open(folder_ / "generations.csv", std::ios::app);
    individuals_.open(folder_ / "individuals.csv", std::ios::app);
    species_.open(folder_ / "species.csv", std::ios::app);
    written_ = before;
  }
  return written;
}

Status ResultsWriter::Append(const GenerationRecord& record, bool last) {
  const int g = record.generation;
  // Objective fitness per species, from the individuals (selection may have used other scores).
  std::map<int, std::pair<double, double>> by_species;  // sum, best
  for (std::size_t i = 0; i < record.population.size(); ++i) {
    const Individual& ind = record.population[i];
    const IndividualResult& r = record.results[i];
    // The environment that set the fitness tells the stop reason.
    const EvaluationResult* worst = &WorstEvaluation(r);
    individuals_ << fmt::format("{},{},{},{},{},{},{:.9g},{:.6g},{},{:.6g},{:.6g},{:.6g},{},{:.6g},{}",
                                g, ind.id, ind.parents[0], ind.parents[1], OriginName(ind.origin),
                                ind.species, r.fitness, r.novelty,
                                StopReasonName(worst->stop_reason), r.behaviour.x(),
                                r.behaviour.y(), r.behaviour.z(), worst->parts, worst->volume,
                                r.seed.physics);
    individuals_ << fmt::format(",{},{:d},{:d},{:.6g},{},{:.6g}", worst->driven_joints,
                                worst->reflection, worst->recursion, worst->max_turn,
                                worst->wave_joints, worst->max_gap);
    if (environments_ > 1) {
      for (const EvaluationResult& e : r.evaluations) {
        individuals_ << fmt::format(",{:.9g},{:.6g}", e.fitness, e.volume);
      }
    }
    individuals_ << "\n";
    auto& [sum, best] = by_species[ind.species];
    sum += r.fitness;
    best = std::max(best, r.fitness);
  }
  const GenerationMorphology m = MorphologyOf(record);
  generations_ << fmt::format("{},{:.9g},{:.9g},{:.9g},{},{},{:.6g},{},{},{},{},{},{},", g,
                              record.best_fitness, record.best_so_far, record.mean_fitness,
                              record.population[record.best].id, record.species.size(),
                              record.threshold, record.evaluations, record.invalid,
                              record.watchdog_stops,
                              record.coverage, record.novelty ? "novelty" : "fitness",
                              record.archive_size)
               << fmt::format("{},{},{:d},{:d},{:.6g},{},{:.6g},{:.6g},{},{},{},{}\n", m.best_parts,
                              m.best_driven_joints, m.best_reflection, m.best_recursion,
                              m.best_max_turn, m.best_wave_joints, m.mean_parts,
                              m.modal_parts_share, m.rotors, m.undulating, m.reflecting,
                              m.recursing);
  for (const SpeciesReport& s : record.species) {
    const auto& [sum, best] = by_species[s.id];
    species_ << fmt::format("{},{},{},{},{},{:.9g},{:.9g},{:.9g},{}\n", g, s.id, s.size, s.age,
                            s.stagnation, s.size > 0 ? sum / s.size : 0.0, best, s.fitness,
                            s.offspring);
  }
  generations_.flush();
  individuals_.flush();
  species_.flush();
  if (!generations_ || !individuals_ || !species_) {
    return DataLossError(fmt::format("{}: writing the CSV files failed (is the disk full?)",
                                     folder_.string()));
  }

  const v1::IndividualRecord best =
      ToRecord(record.population[record.best], record.results[record.best], g);
  const std::string best_text = ToJson(best, true);
  ERO_RETURN_IF_ERROR(WriteTextFileAtomically(folder_ / "best" / BestFileName(g), best_text));
  best_written_[g] = best_text.size();
  if (last) {
    v1::PopulationRecord population;
    population.set_generation(static_cast<std::uint32_t>(g));
    for (std::size_t i = 0; i < record.population.size(); ++i) {
      *population.add_individuals() = ToRecord(record.population[i], record.results[i], g);
    }
    ERO_RETURN_IF_ERROR(
        WriteTextFileAtomically(folder_ / "final_population.json", ToJson(population, true)));
  }
  NoteWritten();
  return Status::Ok();
}

}  // namespace ero
