// Files of the tests: scratch folders, spec files, whole folders read for comparison.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <unistd.h>

#include "common/io/file.h"

namespace ero::proc {

namespace fs = std::filesystem;

inline std::string Read(const fs::path& path) {
  StatusOr<std::string> text = ReadTextFile(path);
  return text.ok() ? *text : std::string();
}

// A fresh, empty folder under the temporary directory, named after the test and this process,
// so that two suites running at once never share one.
inline fs::path Scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("ero_test_" + std::to_string(::getpid()) + "_" + name);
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

// Base64 (as the pages pack their floats) back to bytes.
inline std::string Unbase64(const std::string& in) {
  static const std::string digits =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned bits = 0;
  int count = 0;
  for (const char c : in) {
    const std::size_t d = digits.find(c);
    if (d == std::string::npos) continue;  // '=' padding
    bits = (bits << 6) | static_cast<unsigned>(d);
    count += 6;
    if (count >= 8) {
      count -= 8;
      out.push_back(static_cast<char>((bits >> count) & 0xff));
    }
  }
  return out;
}

}  // namespace ero::proc
