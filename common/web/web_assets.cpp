#include "common/web/web_assets.h"

// Each file is included byte for byte by the assembler, with its end marked by a symbol, so a
// change to a file rebuilds this object (OBJECT_DEPENDS) and nothing is copied at run time.
#define ERO_EMBED(name, path)                                   \
  asm(".section .rodata\n"                                      \
      ".global " #name "_begin\n"                               \
      ".balign 16\n" #name "_begin:\n"                          \
      ".incbin \"" path "\"\n"                                  \
      ".global " #name "_end\n" #name "_end:\n"                 \
      ".byte 0\n"                                               \
      ".previous\n");                                           \
  extern "C" const char name##_begin[];                         \
  extern "C" const char name##_end[];

ERO_EMBED(ero_web_three_js, ERO_THREE_JS)
ERO_EMBED(ero_web_orbit_controls_js, ERO_ORBIT_CONTROLS_JS)
ERO_EMBED(ero_web_chart_js, ERO_CHART_JS)
ERO_EMBED(ero_web_replay_js, ERO_REPLAY_JS)
ERO_EMBED(ero_web_charts_js, ERO_CHARTS_JS)
ERO_EMBED(ero_web_report_js, ERO_REPORT_JS)
ERO_EMBED(ero_web_dashboard_js, ERO_DASHBOARD_JS)
ERO_EMBED(ero_web_css, ERO_CSS)

namespace ero::web {
namespace {

std::string_view Span(const char* begin, const char* end) {
  return std::string_view(begin, static_cast<std::size_t>(end - begin));
}

}  // namespace

std::string_view ThreeJs() { return Span(ero_web_three_js_begin, ero_web_three_js_end); }
std::string_view OrbitControlsJs() {
  return Span(ero_web_orbit_controls_js_begin, ero_web_orbit_controls_js_end);
}
std::string_view ChartJs() { return Span(ero_web_chart_js_begin, ero_web_chart_js_end); }
std::string_view ReplayJs() { return Span(ero_web_replay_js_begin, ero_web_replay_js_end); }
std::string_view ChartsJs() { return Span(ero_web_charts_js_begin, ero_web_charts_js_end); }
std::string_view ReportJs() { return Span(ero_web_report_js_begin, ero_web_report_js_end); }
std::string_view DashboardJs() {
  return Span(ero_web_dashboard_js_begin, ero_web_dashboard_js_end);
}
std::string_view Css() { return Span(ero_web_css_begin, ero_web_css_end); }

}  // namespace ero::web
