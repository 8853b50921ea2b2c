#include "web/replay_page.h"

#include <fmt/format.h>

#include "io/proto_json.h"
#include "web/html.h"
#include "web/web_assets.h"

namespace ero::web {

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
