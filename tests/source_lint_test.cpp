// House rules the compiler does not hold (docs/architecture.md, "Size and errors"): no status is
// dropped unexplained, no source file over 500 lines, no function over 80 lines outside the
// tests — except those docs/architecture.md lists, a list that may only shrink.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "tests/test_files.h"

namespace ero {
namespace {

namespace fs = std::filesystem;

const char* const kLayers[] = {"common", "server", "worker", "client", "bench"};

struct Source {
  std::string path;  // from the root
  std::vector<std::string> lines;
};

std::vector<Source> Sources(const fs::path& root) {
  std::vector<Source> sources;
  for (const char* layer : kLayers) {
    if (!fs::is_directory(root / layer)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root / layer)) {
      const std::string ext = entry.path().extension().string();
      if (!entry.is_regular_file() || (ext != ".h" && ext != ".cpp")) continue;
      Source source{fs::relative(entry.path(), root).generic_string(), {}};
      std::ifstream in(entry.path());
      for (std::string line; std::getline(in, line);) source.lines.push_back(line);
      sources.push_back(std::move(source));
    }
  }
  return sources;
}

// `(void)` in front of a call drops what it returns; [[nodiscard]] Status makes that the only
// way to drop one. Each must say why on the line before.
std::vector<std::string> DroppedResults(const std::vector<Source>& sources) {
  static const std::regex cast(R"(\(void\)\s*[A-Za-z_:]+[A-Za-z_:0-9>.-]*\()");
  std::vector<std::string> found;
  for (const Source& s : sources) {
    for (std::size_t i = 0; i < s.lines.size(); ++i) {
      if (!std::regex_search(s.lines[i], cast)) continue;
      const std::size_t text = i > 0 ? s.lines[i - 1].find_first_not_of(' ') : std::string::npos;
      const bool said = text != std::string::npos && s.lines[i - 1].compare(text, 2, "//") == 0;
      if (!said) found.push_back(s.path + ":" + std::to_string(i + 1) + ": " + s.lines[i]);
    }
  }
  return found;
}

// Functions defined at namespace level (Google style: not indented), by their first line, with
// their length in lines.
std::map<std::string, int> LongFunctions(const std::vector<Source>& sources, int limit) {
  static const std::regex declaration(R"(^[A-Za-z][^;]*\()");
  static const std::regex not_function(R"(^(namespace|struct|class|enum|union|using|template|extern|static_assert)\b)");
  std::map<std::string, int> found;
  for (const Source& s : sources) {
    int start = -1;
    for (int i = 0; i < static_cast<int>(s.lines.size()); ++i) {
      const std::string& line = s.lines[static_cast<std::size_t>(i)];
      if (start < 0) {
        if (!std::regex_search(line, declaration) || std::regex_search(line, not_function)) continue;
        // The signature may go on over a few lines; a body opens at the end of one of them.
        for (int j = i; j < static_cast<int>(s.lines.size()) && j < i + 6; ++j) {
          std::string l = s.lines[static_cast<std::size_t>(j)];
          if (const std::size_t comment = l.find("//"); comment != std::string::npos) {
            l = l.substr(0, l.find_last_not_of(' ', comment - 1) + 1);
          }
          if (l.ends_with(";") || l.ends_with("}")) break;  // a declaration, or a one-liner
          if (l.ends_with("{")) {
            start = i;
            break;
          }
        }
      } else if (line.starts_with("}")) {
        const int length = i - start + 1;
        if (length > limit) {
          found[s.path + ": " + s.lines[static_cast<std::size_t>(start)].substr(0, 60)] = length;
        }
        start = -1;
      }
    }
  }
  return found;
}

std::string Lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  return out;
}

// The functions over 80 lines that docs/architecture.md lists (file: first line), with the
// lengths it gives, from its table, so that the list there is the list here.
std::map<std::string, int> ListedLongFunctions() {
  const std::string text = proc::Read(fs::path(ERO_SOURCE_DIR) / "docs" / "architecture.md");
  const std::size_t table = text.find("| file | function");
  const std::string doc = table == std::string::npos ? std::string() : text.substr(table);
  std::map<std::string, int> listed;
  static const std::regex row(R"(\n\| `([^`]+)` \| `([^`]+)` \| (\d+) \|)");
  for (auto it = std::sregex_iterator(doc.begin(), doc.end(), row); it != std::sregex_iterator(); ++it) {
    listed[(*it)[1].str() + ": " + (*it)[2].str()] = std::stoi((*it)[3].str());
  }
  return listed;
}

TEST(SourceLintTest, NoResultIsDroppedUnexplained) {
  const std::vector<Source> sources = Sources(ERO_SOURCE_DIR);
  ASSERT_GT(sources.size(), 100u);
  const std::vector<std::string> dropped = DroppedResults(sources);
  EXPECT_TRUE(dropped.empty()) << Lines(dropped);
}

TEST(SourceLintTest, NoSourceFileIsOver500Lines) {
  const std::vector<Source> sources = Sources(ERO_SOURCE_DIR);
  ASSERT_GT(sources.size(), 100u);
  std::vector<std::string> long_files;
  for (const Source& s : sources) {
    if (s.lines.size() > 500) long_files.push_back(s.path + ": " + std::to_string(s.lines.size()));
  }
  EXPECT_TRUE(long_files.empty()) << Lines(long_files);
}

TEST(SourceLintTest, NoFunctionIsOver80LinesButThoseTheArchitectureDocLists) {
  const std::map<std::string, int> listed = ListedLongFunctions();
  std::vector<std::string> unlisted, gone, miscounted;
  const std::map<std::string, int> found = LongFunctions(Sources(ERO_SOURCE_DIR), 80);
  for (const auto& [function, length] : found) {
    const auto it = listed.find(function);
    if (it == listed.end()) {
      unlisted.push_back(function + " (" + std::to_string(length) + " lines)");
    } else if (it->second != length) {
      miscounted.push_back(function + ": " + std::to_string(length) + " lines, listed with " +
                           std::to_string(it->second));
    }
  }
  for (const auto& [function, length] : listed) {
    if (!found.contains(function)) gone.push_back(function);
  }
  EXPECT_TRUE(unlisted.empty()) << "split these, or list them in docs/architecture.md:\n"
                                << Lines(unlisted);
  EXPECT_TRUE(gone.empty()) << "no longer over 80 lines: take them off docs/architecture.md's list:\n"
                            << Lines(gone);
  EXPECT_TRUE(miscounted.empty()) << "docs/architecture.md gives these another length:\n"
                                  << Lines(miscounted);
}

TEST(SourceLintTest, TheChecksFindWhatTheyLookFor) {
  std::vector<Source> sources = {
      {"common/a.cpp",
       {"Status F() {", "  (void)Save();", "  // The file is gone either way.", "  (void)Remove();",
        "  return Status::Ok();", "}"}},
      {"server/b.cpp",
       {"bool Short(int x) { return x > 0; }", "int Declared(int x);  // elsewhere",
        "int Long(int x,", "         int y) {"}},
  };
  for (int i = 0; i < 81; ++i) sources[1].lines.push_back("  ++x;");
  sources[1].lines.push_back("}");
  sources[0].lines.insert(sources[0].lines.begin() + 4, "  x = 1;  // a trailing comment");
  sources[0].lines.insert(sources[0].lines.begin() + 5, "  (void)Flush();");
  EXPECT_EQ(DroppedResults(sources), (std::vector<std::string>{"common/a.cpp:2:   (void)Save();",
                                                              "common/a.cpp:6:   (void)Flush();"}));
  const std::map<std::string, int> long_functions = LongFunctions(sources, 80);
  ASSERT_EQ(long_functions.size(), 1u);
  EXPECT_EQ(long_functions.begin()->first, "server/b.cpp: int Long(int x,");
  EXPECT_EQ(long_functions.begin()->second, 84);
}

}  // namespace
}  // namespace ero
