// The layers of the tree (docs/architecture.md): every include is written from the one include
// root, and runs only downwards: client → server, worker → common → proto; server and worker never
// include each other; common includes neither. Benchmarks and tests may include any layer.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/test_files.h"

namespace ero {
namespace {

namespace fs = std::filesystem;

// The layer a path in the tree belongs to: its first folder ("ero/v1/…" and "grpc/health/v1/…"
// are the generated proto).
std::string LayerOf(const std::string& path) {
  if (path.rfind("ero/v1/", 0) == 0 || path.rfind("grpc/health/v1/", 0) == 0) return "proto";
  const std::size_t slash = path.find('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash);
}

// What each layer may include besides itself.
const std::map<std::string, std::set<std::string>>& Allowed() {
  static const std::map<std::string, std::set<std::string>> allowed = {
      {"proto", {}},
      {"common", {"proto"}},
      {"worker", {"common", "proto"}},
      {"server", {"common", "proto"}},
      {"client", {"server", "worker", "common", "proto"}},
      {"bench", {"server", "worker", "common", "proto"}},
      {"tests", {"client", "bench", "server", "worker", "common", "proto"}},
  };
  return allowed;
}

struct Scan {
  int files = 0;
  std::vector<std::string> problems;  // "FILE:LINE: …"
};

// Every quoted include of every C++ file under the layers of `root`, checked against Allowed().
Scan IncludeProblems(const fs::path& root) {
  static const std::regex include(R"(^\s*#\s*include\s+"([^"]+)\")");
  Scan scan;
  for (const auto& [layer, may] : Allowed()) {
    if (layer == "proto" || !fs::is_directory(root / layer)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root / layer)) {
      const std::string ext = entry.path().extension().string();
      if (!entry.is_regular_file() || (ext != ".h" && ext != ".cpp")) continue;
      ++scan.files;
      const std::string file = fs::relative(entry.path(), root).generic_string();
      std::ifstream in(entry.path());
      std::string line;
      for (int number = 1; std::getline(in, line); ++number) {
        std::smatch match;
        if (!std::regex_search(line, match, include)) continue;
        const std::string target = match[1];
        const std::string where = file + ":" + std::to_string(number) + ": \"" + target + "\"";
        const std::string to = LayerOf(target);
        if (!Allowed().contains(to) ||
            (to != "proto" && !fs::exists(root / target))) {
          scan.problems.push_back(where + " is not written from the include root");
        } else if (to != layer && !may.contains(to)) {
          scan.problems.push_back(where + ": " + layer + " may not include " + to);
        }
      }
    }
  }
  return scan;
}

std::string Lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  return out;
}

TEST(IncludeLayersTest, TheTreeIncludesOnlyDownwardsFromOneRoot) {
  const Scan scan = IncludeProblems(ERO_SOURCE_DIR);
  EXPECT_GT(scan.files, 150) << "the scan missed the tree";
  EXPECT_TRUE(scan.problems.empty()) << Lines(scan.problems);
}

TEST(IncludeLayersTest, BackwardsAndRelativeIncludesAreFound) {
  const fs::path root = proc::Scratch("include_layers");
  const auto write = [&](const std::string& path, const std::string& text) {
    fs::create_directories((root / path).parent_path());
    std::ofstream(root / path) << text;
  };
  write("server/neat/evolution.h", "#pragma once\n");
  write("worker/sim/simulation.h", "#pragma once\n#include \"common/genome/genome.h\"\n");
  write("common/genome/genome.h", "#pragma once\n#include \"ero/v1/genome.pb.h\"\n");
  write("common/genome/bad.h", "#include \"server/neat/evolution.h\"\n");
  write("worker/sim/bad.cpp", "#include <vector>\n#include \"server/neat/evolution.h\"\n");
  write("server/neat/bad.cpp", "#include \"worker/sim/simulation.h\"\n");
  write("server/neat/relative.cpp", "#include \"evolution.h\"\n");
  write("client/main.cpp", "#include \"server/neat/evolution.h\"\n#include \"worker/sim/simulation.h\"\n");

  const Scan scan = IncludeProblems(root);
  EXPECT_EQ(scan.files, 8);
  const std::set<std::string> problems(scan.problems.begin(), scan.problems.end());
  const std::set<std::string> expected = {
      "common/genome/bad.h:1: \"server/neat/evolution.h\": common may not include server",
      "worker/sim/bad.cpp:2: \"server/neat/evolution.h\": worker may not include server",
      "server/neat/bad.cpp:1: \"worker/sim/simulation.h\": server may not include worker",
      "server/neat/relative.cpp:1: \"evolution.h\" is not written from the include root",
  };
  EXPECT_EQ(problems, expected) << Lines(scan.problems);
}

}  // namespace
}  // namespace ero
