#include "common/web/replay_page.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/io/proto_json.h"
#include "common/web/html.h"
#include "common/web/web_assets.h"

namespace ero::web {

std::string ReplayProblem(const v1::Replay& replay) {
  const long frames = replay.time_size();
  const long parts = replay.parts_size();
  if (replay.poses_size() != frames * parts * 7) {
    return fmt::format("poses: {} numbers for {} frames of {} parts (7 each expected)",
                       replay.poses_size(), frames, parts);
  }
  if (replay.centre_of_mass_size() != frames * 3) {
    return fmt::format("centre_of_mass: {} numbers for {} frames (3 each expected)",
                       replay.centre_of_mass_size(), frames);
  }
  for (int i = 0; i < parts; ++i) {
    const v1::ReplayPart& part = replay.parts(i);
    if (part.parent() < -1 || part.parent() >= i || (i > 0 && part.parent() < 0)) {
      return fmt::format("parts[{}].parent: {} is not an earlier part", i, part.parent());
    }
    for (const double side : {part.size().x(), part.size().y(), part.size().z()}) {
      if (!(side > 0.0 && side < 1e6)) return fmt::format("parts[{}].size: not a box", i);
    }
  }
  const auto finite = [](const auto& values) {
    return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
  };
  if (!finite(replay.time()) || !finite(replay.poses()) || !finite(replay.centre_of_mass())) {
    return "a frame holds a number that is not finite";
  }
  return "";
}

std::string ReplayData(const v1::Replay& replay) {
  v1::Replay meta = replay;
  meta.clear_time();
  meta.clear_poses();
  meta.clear_centre_of_mass();
  return fmt::format(R"({{"replay":{},"time":"{}","poses":"{}","centre_of_mass":"{}"}})",
                     ToJson(meta, false, true), PackedFloats(replay.time()),
                     PackedFloats(replay.poses()), PackedFloats(replay.centre_of_mass()));
}

std::string ReplayPage(const v1::Replay& replay) {
  std::string page = PageStart(replay.title() + " - replay", "ero-replay-page");
  page += "<div id=\"ero-replay\" class=\"ero-replay\"></div>\n";
  page += "<script type=\"application/json\" id=\"ero-replay-data\">";
  page += ScriptSafe(ReplayData(replay));
  page += "</script>\n";
  page += InlineScripts({ThreeJs(), OrbitControlsJs(), ReplayJs()});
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
