// Real headless Chromium for the browser tests (Debian's `chromium`, installed by
// `scripts/setup.sh --test`): WebGL through SwiftShader, the page's own self-test read back
// from the DOM it leaves.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <fmt/format.h>

namespace ero::browser {

// The Chromium binary: $ERO_CHROMIUM, else `chromium` on the PATH.
inline std::string Chromium() {
  const char* env = std::getenv("ERO_CHROMIUM");
  return env && *env ? env : "chromium";
}

inline bool ChromiumFound() {
  return std::system(fmt::format("command -v '{}' >/dev/null 2>&1", Chromium()).c_str()) == 0;
}

// The flags every test run uses: headless, software WebGL, its own profile under `scratch`.
inline std::string Flags(const std::filesystem::path& scratch) {
  return fmt::format(
      "--headless --no-sandbox --use-gl=swiftshader --enable-unsafe-swiftshader "
      "--disable-gpu-sandbox --no-first-run --window-size=1200,800 --user-data-dir='{}'",
      (scratch / "chromium-profile").string());
}

// Runs `command` and returns its standard output.
inline std::string Capture(const std::string& command) {
  std::string out;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[65536];
    std::size_t n;
    while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
    pclose(pipe);
  }
  return out;
}

// The DOM of `url` once it has loaded and its scripts ran, as Chromium prints it. With a
// virtual time budget, timers and animation frames run that many virtual milliseconds first;
// without one (a live page), the DOM is taken at the load event.
inline std::string DumpDom(const std::string& url, const std::filesystem::path& scratch,
                           bool virtual_time = true) {
  return Capture(fmt::format("timeout 120 '{}' {} {} --dump-dom '{}' 2>'{}'", Chromium(),
                             Flags(scratch), virtual_time ? "--virtual-time-budget=3000" : "",
                             url, (scratch / "chromium.log").string()));
}

// The text of the element <pre id="`id`"> in `dom` (HTML-escaped as Chromium serialises it:
// only &, < and > matter for JSON), or "" when it is not there.
inline std::string PreText(const std::string& dom, const std::string& id) {
  const std::size_t begin = dom.find(fmt::format("<pre id=\"{}\"", id));
  if (begin == std::string::npos) return "";
  const std::size_t start = dom.find('>', begin) + 1;
  const std::size_t end = dom.find("</pre>", start);
  std::string text = dom.substr(start, end == std::string::npos ? std::string::npos : end - start);
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 5, "&amp;") == 0) { out += '&'; i += 4; }
    else if (text.compare(i, 4, "&lt;") == 0) { out += '<'; i += 3; }
    else if (text.compare(i, 4, "&gt;") == 0) { out += '>'; i += 3; }
    else out += text[i];
  }
  return out;
}

}  // namespace ero::browser
