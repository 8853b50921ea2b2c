#include "common/web/report_page.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include "common/web/html.h"
#include "common/web/replay_page.h"
#include "common/web/web_assets.h"

namespace ero::web {
namespace {

// The generations.csv columns the charts use; the others stay in the file.
constexpr const char* kGenerationColumns[] = {
    "generation", "best_fitness", "best_so_far", "mean_fitness", "species", "threshold",
    "evaluations", "invalid", "watchdog_stops", "coverage"};
// ... and the body plans' (docs/data.md), in the folders that have them.
constexpr const char* kMorphologyColumns[] = {"generation", "best_parts", "mean_parts",
                                              "modal_parts_share", "rotors", "undulating",
                                              "reflecting", "recursing"};

// robustness.csv's checked rows: {"generation": [...], "robust_fitness": [...], "alarm": [...]}.
StatusOr<std::string> RobustnessJson(const CsvTable& table) {
  ERO_ASSIGN_OR_RETURN(const int generation, table.Column("generation"));
  ERO_ASSIGN_OR_RETURN(const int robust, table.Column("robust_fitness"));
  ERO_ASSIGN_OR_RETURN(const int alarm, table.Column("alarm"));
  std::string g = "[", r = "[", a = "[";
  for (int row = 0; row < table.rows(); ++row) {
    if (table.Cell(row, robust).empty()) continue;  // (a check given up)
    const bool first = g.size() == 1;
    g += (first ? "" : ",") + table.Cell(row, generation);
    r += (first ? "" : ",") + JsonNumber(std::strtod(table.Cell(row, robust).c_str(), nullptr));
    a += (first ? "" : ",") + std::string(table.Cell(row, alarm) == "1" ? "1" : "0");
  }
  return fmt::format(R"({{"generation":{}],"robust_fitness":{}],"alarm":{}]}})", g, r, a);
}

std::string NumberArray(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    out += JsonNumber(values[i]);
  }
  return out + "]";
}

StatusOr<std::string> Columns(const CsvTable& table, const std::vector<const char*>& names,
                              bool optional) {
  std::string out = "{";
  bool first = true;
  for (const char* name : names) {
    if (optional && !table.Has(name)) continue;
    ERO_ASSIGN_OR_RETURN(std::vector<double> values, table.Numbers(name));
    out += fmt::format("{}{}:{}", first ? "" : ",", JsonString(name), NumberArray(values));
    first = false;
  }
  return out + "}";
}

std::vector<float> Floats(const std::vector<double>& values) {
  return std::vector<float>(values.begin(), values.end());
}

std::string AlgorithmName(const v1::ProjectSpec& spec) {
  switch (spec.algorithm()) {
    case v1::ProjectSpec::STANDARD_GA: return "standard GA";
    case v1::ProjectSpec::RANDOM_SEARCH: return "random search";
    default: return "HierarchicalNEAT";
  }
}

std::string ObjectiveName(const v1::ProjectSpec& spec) {
  if (spec.search().objective() != v1::SearchSpec::NOVELTY) return "fitness";
  if (spec.search().has_switch_to_fitness_at() && spec.search().switch_to_fitness_at() > 0) {
    return fmt::format("novelty, fitness from generation {}", spec.search().switch_to_fitness_at());
  }
  return fmt::format("novelty (k = {}, threshold {:g})", spec.search().novelty_k(),
                     spec.search().novelty_threshold());
}

std::string FitnessName(const v1::ProjectSpec& spec) {
  switch (spec.evaluation().fitness()) {
    case v1::EvaluationSpec::SPEED: return "speed, m/s";
    case v1::EvaluationSpec::TARGET: return "nearer the target, m (Eq. 4.2)";
    default: return "distance, m";
  }
}

}  // namespace

StatusOr<RunData> MakeRunData(const v1::ProjectSpec& spec, const RunTables& tables) {
  RunData data;
  data.name = spec.name();
  ERO_ASSIGN_OR_RETURN(
      std::string generations,
      Columns(tables.generations, {std::begin(kGenerationColumns), std::end(kGenerationColumns)},
              false));
  std::string selection = "[";
  if (tables.generations.Has("selection")) {
    const int column = *tables.generations.Column("selection");
    for (int r = 0; r < tables.generations.rows(); ++r) {
      selection += (r ? "," : "") + JsonString(tables.generations.Cell(r, column));
    }
  }
  selection += "]";
  ERO_ASSIGN_OR_RETURN(std::string species,
                       Columns(tables.species, {"generation", "species", "size"}, false));

  // Every individual: generation, fitness and final position, as packed floats.
  std::string individuals = fmt::format("{{\"count\":{}", tables.individuals.rows());
  for (auto [column, key] : {std::pair{"generation", "generation"}, std::pair{"fitness", "fitness"},
                             std::pair{"behaviour_x_m", "x"}, std::pair{"behaviour_y_m", "y"},
                             std::pair{"behaviour_z_m", "z"}}) {
    // Folders written before the units were in the names: behaviour_x.
    std::string name = column;
    if (!tables.individuals.Has(name) && name.size() > 2 && name.compare(name.size() - 2, 2, "_m") == 0) {
      name.resize(name.size() - 2);
    }
    ERO_ASSIGN_OR_RETURN(std::vector<double> values, tables.individuals.Numbers(name));
    individuals += fmt::format(",\"{}\":\"{}\"", key, PackedFloats(Floats(values)));
  }
  individuals += "}";

  // The facts at the top of the page.
  const std::vector<double> best = *tables.generations.Numbers("best_fitness");
  const std::vector<double> evaluations = *tables.generations.Numbers("evaluations");
  int best_generation = -1;
  double best_value = 0.0;
  for (std::size_t g = 0; g < best.size(); ++g) {
    if (best_generation < 0 || best[g] > best_value) {
      best_value = best[g];
      best_generation = static_cast<int>(g);
    }
  }
  double total = 0.0;
  for (double e : evaluations) total += e;
  std::string environments;
  std::string environments_json = "[";
  for (const auto& e : spec.evaluation().environments()) {
    environments_json += (environments.empty() ? "" : ",") + JsonString(e.name());
    environments += (environments.empty() ? "" : ", ") + e.name();
  }
  if (environments.empty()) {
    environments = "water";
    environments_json += "\"water\"";
  }
  environments_json += "]";
  const std::vector<std::pair<std::string, std::string>> facts = {
      {"seed", std::to_string(spec.seed())},
      {"population", std::to_string(spec.population_size())},
      {"generations", fmt::format("{} of {}", best.size(), spec.generations())},
      {"algorithm", AlgorithmName(spec)},
      {"selection", ObjectiveName(spec)},
      {"environments", environments},
      {"test", fmt::format("{:g} s, fitness = {}", spec.evaluation().seconds(), FitnessName(spec))},
      {"learning", spec.evaluation().learning().enabled() ? "yes (3.2)" : "no"},
      {"best found", best_generation < 0 ? "-" : fmt::format("{:.6g} in generation {}", best_value,
                                                             best_generation)},
      {"last best", best.empty() ? "-" : fmt::format("{:.6g}", best.back())},
      {"evaluations", fmt::format("{:.0f}", total)},
  };
  std::string facts_json = "[";
  for (std::size_t i = 0; i < facts.size(); ++i) {
    facts_json += fmt::format("{}[{},{}]", i ? "," : "", JsonString(facts[i].first),
                              JsonString(facts[i].second));
  }
  facts_json += "]";
  std::string spec_text;
  google::protobuf::TextFormat::PrintToString(spec, &spec_text);

  const bool novelty = spec.search().objective() == v1::SearchSpec::NOVELTY;
  std::string morphology = "null";
  if (tables.generations.Has("best_parts")) {
    ERO_ASSIGN_OR_RETURN(
        morphology,
        Columns(tables.generations, {std::begin(kMorphologyColumns), std::end(kMorphologyColumns)},
                false));
  }
  std::string robustness = "null";
  if (tables.robustness) {
    ERO_ASSIGN_OR_RETURN(robustness, RobustnessJson(*tables.robustness));
  }
  data.json = fmt::format(
      "{{\"name\":{},\"facts\":{},\"spec\":{},\"unit\":{},\"novelty\":{},\"generations\":{},"
      "\"selection\":{},\"species\":{},\"individuals\":{},\"environments\":{},"
      "\"compatibility\":{},\"morphology\":{},\"robustness\":{}}}",
      JsonString(spec.name()), facts_json, JsonString(spec_text),
      JsonString(spec.evaluation().fitness() == v1::EvaluationSpec::SPEED ? "m/s" : "m"),
      novelty ? "true" : "false", generations, selection, species, individuals, environments_json,
      tables.compatibility.empty() ? "null" : tables.compatibility, morphology, robustness);
  return data;
}

StatusOr<RunTables> ReadRunTables(const std::filesystem::path& folder) {
  RunTables tables;
  for (auto [name, table] : {std::pair{"generations.csv", &tables.generations},
                             std::pair{"individuals.csv", &tables.individuals},
                             std::pair{"species.csv", &tables.species}}) {
    ERO_ASSIGN_OR_RETURN(*table, CsvTable::Read(folder / name));
  }
  std::error_code ec;
  if (std::filesystem::exists(folder / "robustness.csv", ec)) {
    ERO_ASSIGN_OR_RETURN(CsvTable checks, CsvTable::Read(folder / "robustness.csv"));
    tables.robustness = std::move(checks);
  }
  return tables;
}

std::string CompatibilityJson(int population, int generation, const std::vector<int>& species,
                              const std::vector<double>& distance) {
  std::string bytes(distance.size(), '\0');
  for (std::size_t i = 0; i < distance.size(); ++i) {
    bytes[i] = static_cast<char>(std::lround(std::clamp(distance[i], 0.0, 1.0) * 255.0));
  }
  std::string rows = "[";
  for (std::size_t i = 0; i < species.size(); ++i) rows += (i ? "," : "") + std::to_string(species[i]);
  return fmt::format(R"({{"population":{},"generation":{},"species":{}],"distance":"{}"}})",
                     population, generation, rows, Base64(bytes.data(), bytes.size()));
}

std::string ReportPage(const RunData& data) {
  std::string replays = "[";
  for (std::size_t i = 0; i < data.replays.size(); ++i) {
    replays += fmt::format("{}{{\"generation\":{},\"data\":{}}}", i ? "," : "",
                           data.replays[i].generation, ReplayData(data.replays[i].replay));
  }
  replays += "]";
  std::string page = PageStart(data.name + " - report", "ero-report-page");
  page += "<div id=\"ero-report\"></div>\n";
  page += "<script type=\"application/json\" id=\"ero-run-data\">";
  page += ScriptSafe(data.json);
  page += "</script>\n<script type=\"application/json\" id=\"ero-replays-data\">";
  page += ScriptSafe(replays);
  page += "</script>\n";
  page += InlineScripts({ChartJs(), ThreeJs(), OrbitControlsJs(), ReplayJs(), ChartsJs(), ReportJs()});
  page +=
      "<script>\n"
      "window.eroReport = EroReport.mount(document.getElementById('ero-report'),\n"
      "  JSON.parse(document.getElementById('ero-run-data').textContent),\n"
      "  JSON.parse(document.getElementById('ero-replays-data').textContent));\n"
      "if (location.hash.indexOf('selftest') >= 0) {\n"
      "  // After the first frame, once the charts in view have been drawn; or, when no frame\n"
      "  // comes (a headless browser whose compositor is not up yet), after 1.5 s anyway.\n"
      "  let written = false;\n"
      "  const write = () => {\n"
      "    if (written) return;\n"
      "    written = true;\n"
      "    const pre = document.createElement('pre');\n"
      "    pre.id = 'ero-selftest';\n"
      "    pre.textContent = JSON.stringify(window.eroReport.selfTest(window.eroErrors));\n"
      "    document.body.appendChild(pre);\n"
      "  };\n"
      "  requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(write, 100)));\n"
      "  setTimeout(write, 1500);\n"
      "}\n"
      "</script>\n</body>\n</html>\n";
  return page;
}

}  // namespace ero::web
