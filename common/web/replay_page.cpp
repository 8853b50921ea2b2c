#include "web/replay_page.h"

#include <cstdint>
#include <cstring>

#include <fmt/format.h>

#include "io/proto_json.h"
#include "web/web_assets.h"

namespace ero::web {
namespace {

std::string Base64(const void* data, std::size_t size) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const std::uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int shift : {18, 12, 6, 0}) out += kAlphabet[(v >> shift) & 63];
  }
  if (i < size) {
    std::uint32_t v = bytes[i] << 16;
    if (i + 1 < size) v |= bytes[i + 1] << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// The floats' bytes as the browser's Float32Array reads them (little-endian everywhere ERO
// builds; static_assert below).
std::string PackedFloats(const google::protobuf::RepeatedField<float>& values) {
  return Base64(values.data(), static_cast<std::size_t>(values.size()) * sizeof(float));
}

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "replay floats are little-endian");

// First in the page: every error and console.error, for the browser tests (selftest).
constexpr const char* kErrorCollector =
    "<script>\n"
    "window.eroErrors = [];\n"
    "window.addEventListener('error', (e) => window.eroErrors.push(String(e.message)));\n"
    "(function () {\n"
    "  const original = console.error;\n"
    "  console.error = function () {\n"
    "    window.eroErrors.push(Array.prototype.join.call(arguments, ' '));\n"
    "    original.apply(console, arguments);\n"
    "  };\n"
    "})();\n"
    "</script>\n";

}  // namespace

std::string ReplayData(const v1::Replay& replay) {
  v1::Replay meta = replay;
  meta.clear_time();
  meta.clear_poses();
  meta.clear_centre_of_mass();
  return fmt::format(R"({{"replay":{},"time":"{}","poses":"{}","centre_of_mass":"{}"}})",
                     ToJson(meta, false, true), PackedFloats(replay.time()),
                     PackedFloats(replay.poses()), PackedFloats(replay.centre_of_mass()));
}

std::string ScriptSafe(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') {
      out += "<\\/";
      ++i;
    } else {
      out += text[i];
    }
  }
  return out;
}

std::string HtmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string ReplayPage(const v1::Replay& replay) {
  std::string page;
  page += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += fmt::format("<title>{} - ERO replay</title>\n", HtmlEscape(replay.title()));
  page += "<style>\n";
  page += Css();
  page += "</style>\n";
  page += kErrorCollector;
  page += "</head>\n<body class=\"ero-replay-page\">\n";
  page += "<div id=\"ero-replay\" class=\"ero-replay\"></div>\n";
  page += "<script type=\"application/json\" id=\"ero-replay-data\">";
  page += ScriptSafe(ReplayData(replay));
  page += "</script>\n";
  for (std::string_view script : {ThreeJs(), OrbitControlsJs(), ReplayJs()}) {
    page += "<script>\n";
    page += script;
    page += "\n</script>\n";
  }
  page +=
      "<script>\n"
      "window.eroPlayer = EroReplay.mount(document.getElementById('ero-replay'),\n"
      "  JSON.parse(document.getElementById('ero-replay-data').textContent));\n"
      "if (location.hash.indexOf('selftest') >= 0) {\n"
      "  const pre = document.createElement('pre');\n"
      "  pre.id = 'ero-selftest';\n"
      "  pre.textContent = JSON.stringify(window.eroPlayer.selfTest(window.eroErrors));\n"
      "  document.body.appendChild(pre);\n"
      "}\n"
      "</script>\n</body>\n</html>\n";
  return page;
}

}  // namespace ero::web
