// Files of the tests: scratch folders, spec files, whole folders read for comparison.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "io/file.h"

namespace ero::proc {

namespace fs = std::filesystem;

inline std::string Read(const fs::path& path) {
  StatusOr<std::string> text = ReadTextFile(path);
  return text.ok() ? *text : std::string();
}

// A fresh, empty folder under the temporary directory, named after the test.
inline fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ero_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Writes DIR/NAME.txtpb.
inline fs::path WriteSpec(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path path = dir / (name + ".txtpb");
  std::ofstream(path) << text;
  return path;
}

// Every file under `dir`: relative path (with /) -> contents.
inline std::map<std::string, std::string> Folder(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      files[fs::relative(entry.path(), dir).generic_string()] = *ReadTextFile(entry.path());
    }
  }
  return files;
}

}  // namespace ero::proc
