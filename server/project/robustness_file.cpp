#include "server/project/robustness_file.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "ero/v1/results.pb.h"
#include "server/project/results_writer.h"

namespace ero {
namespace {

constexpr const char kHeader[] =
    "generation,best_id,fitness,substeps,robust_fitness,kept,alarm,note\n";

}  // namespace

double KeptShare(const CheckReport& report) {
  return report.fitness > 0.0 ? report.robust_fitness / report.fitness : 1.0;
}

StatusOr<std::unique_ptr<RobustnessFile>> RobustnessFile::Create(
    const std::filesystem::path& folder) {
  ERO_RETURN_IF_ERROR(WriteTextFileAtomically(folder / kName, kHeader));
  return std::unique_ptr<RobustnessFile>(new RobustnessFile(folder, 0));
}

StatusOr<std::unique_ptr<RobustnessFile>> RobustnessFile::Resume(
    const std::filesystem::path& folder, int finished) {
  std::error_code ec;
  if (!std::filesystem::exists(folder / kName, ec)) return std::unique_ptr<RobustnessFile>();
  ERO_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(folder / kName));
  // The rows of the generations finished, in order from 0; a row cut short by a stop, or one of
  // a generation to be done again, goes.
  std::istringstream in(text);
  std::string line, kept = kHeader;
  std::getline(in, line);
  int next = 0;
  while (std::getline(in, line)) {
    int generation = -1;
    if (std::sscanf(line.c_str(), "%d,", &generation) != 1 || generation != next ||
        generation >= finished || in.eof()) {
      break;
    }
    kept += line + "\n";
    ++next;
  }
  ERO_RETURN_IF_ERROR(WriteTextFileAtomically(folder / kName, kept));
  return std::unique_ptr<RobustnessFile>(new RobustnessFile(folder, next));
}

Status RobustnessFile::Append(const CheckReport& r) {
  std::ofstream out(folder_ / kName, std::ios::app);
  if (r.checked) {
    out << fmt::format("{},{},{:.9g},{},{:.9g},{:.6g},{:d},\n", r.generation, r.id, r.fitness,
                       r.substeps, r.robust_fitness, KeptShare(r), r.alarm);
  } else {
    // (A note of a comma-free line, for a CSV reader.)
    std::string note = r.error;
    for (char& c : note) c = c == ',' || c == '\n' ? ';' : c;
    out << fmt::format("{},{},{:.9g},{},,,,not checked: {}\n", r.generation, r.id, r.fitness,
                       r.substeps, note);
  }
  out.flush();
  if (!out) {
    return DataLossError(fmt::format("{}: writing failed (is the disk full?)",
                                     (folder_ / kName).string()));
  }
  return Status::Ok();
}

Status RobustnessFile::Write(const CheckReport& report) {
  if (report.generation < next_) return Status::Ok();
  held_[report.generation] = report;
  while (!held_.empty() && held_.begin()->first == next_) {
    ERO_RETURN_IF_ERROR(Append(held_.begin()->second));
    held_.erase(held_.begin());
    ++next_;
  }
  return Status::Ok();
}

StatusOr<std::vector<CheckRequest>> RobustnessFile::Unchecked(int finished) const {
  std::vector<CheckRequest> out;
  for (int g = next_; g < finished; ++g) {
    if (held_.count(g)) continue;
    const std::filesystem::path path = folder_ / "best" / BestFileName(g);
    ERO_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
    v1::IndividualRecord record;
    if (Status parsed = ParseJson(text, &record); !parsed.ok()) {
      return DataLossError(fmt::format("{}: {}", path.string(), parsed.message()));
    }
    StatusOr<Genome> genome = FromProto(record.genome());
    if (!genome.ok()) {
      return DataLossError(fmt::format("{}: {}", path.string(), genome.status().message()));
    }
    out.push_back(CheckRequest{g, record.id(), *std::move(genome),
                               EvaluationSeed(record.seed(), record.learning_seed()),
                               record.fitness()});
  }
  return out;
}

}  // namespace ero
