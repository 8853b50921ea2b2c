#include "common/web/html.h"

#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include "common/web/web_assets.h"

namespace ero::web {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "page floats are little-endian");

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

std::string Base64(const void* data, std::size_t size) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) |
                            bytes[i + 2];
    for (int shift : {18, 12, 6, 0}) out += kAlphabet[(v >> shift) & 63];
  }
  if (i < size) {
    std::uint32_t v = std::uint32_t{bytes[i]} << 16;
    if (i + 1 < size) v |= std::uint32_t{bytes[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string PackedFloats(const google::protobuf::RepeatedField<float>& values) {
  return Base64(values.data(), static_cast<std::size_t>(values.size()) * sizeof(float));
}

std::string PackedFloats(const std::vector<float>& values) {
  return Base64(values.data(), values.size() * sizeof(float));
}

std::string_view ErrorCollectorScript() {
  return "<script>\n"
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
}

std::string PageStart(std::string_view title, std::string_view body_class) {
  std::string page = "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += fmt::format("<title>{} - ERO</title>\n<style>\n", HtmlEscape(title));
  page += Css();
  page += "</style>\n";
  page += ErrorCollectorScript();
  page += fmt::format("</head>\n<body class=\"{}\">\n", body_class);
  return page;
}

std::string InlineScripts(const std::vector<std::string_view>& scripts) {
  std::string out;
  for (std::string_view script : scripts) {
    out += "<script>\n";
    out += script;
    out += "\n</script>\n";
  }
  return out;
}

}  // namespace ero::web
