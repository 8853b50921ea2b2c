// The offline report of a results folder (docs/report.md): the run's facts and spec, the
// fitness graph (thesis Fig. 2.17), the speciation graph (Fig. 2.18), behaviour coverage and
// final positions (Figs. 4.5, 4.6), the replayed creatures' trajectories (Fig. 4.3) and their
// 3D replays, in one HTML file with Chart.js and three.js inlined. Pure functions of the data.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/io/csv.h"
#include "common/status/status.h"
#include "ero/v1/replay.pb.h"
#include "ero/v1/spec.pb.h"

namespace ero::web {

// The CSV files of a results folder, and what else the graphs draw.
struct RunTables {
  CsvTable generations;
  CsvTable individuals;
  CsvTable species;
  std::optional<CsvTable> robustness;  // the integration checks, when the run made them
  std::string compatibility;  // CompatibilityJson of a population, or empty: none
};

// The CSV files of the results folder `folder` (robustness.csv when there is one); DataLoss or
// NotFound naming the file that cannot be read.
StatusOr<RunTables> ReadRunTables(const std::filesystem::path& folder);

// The compatibility map's data (Fig. 2.16; server/neat MapCompatibility): {"population": the
// individuals it was drawn from, "generation", "species": per row, "distance": base64 of one
// byte per cell, row-major, 0..255 for distances 0..1}.
std::string CompatibilityJson(int population, int generation, const std::vector<int>& species,
                              const std::vector<double>& distance);

struct RunReplay {
  int generation = 0;  // whose best it is
  v1::Replay replay;
};

struct RunData {
  std::string name;
  std::string json;               // the charts' data: every table column they draw, as JSON
  std::vector<RunReplay> replays;
};

// The charts' data of a run (docs/report.md, "The data"); DataLoss naming the file, row and
// column when a table is damaged.
StatusOr<RunData> MakeRunData(const v1::ProjectSpec& spec_as_run, const RunTables& tables);

// The report page.
std::string ReportPage(const RunData& data);

}  // namespace ero::web
