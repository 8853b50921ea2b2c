// The 3D replay of one creature as a web page (docs/replay.md): the viewer (assets/replay.js,
// on three.js) with the replay's data, in one HTML file that opens offline in any browser.
// Pure functions of the replay.
#pragma once

#include <string>
#include <string_view>

#include "ero/v1/replay.pb.h"

namespace ero::web {

// The replay as the viewer reads it: one JSON object, {"replay": the message without its
// packed arrays (proto field names), "time", "poses", "centre_of_mass": each the array's
// little-endian float32 bytes in base64}.
std::string ReplayData(const v1::Replay& replay);

// A page that plays `replay`: play/pause, speed, time slider, a camera that follows the
// creature or stays, the centre-of-mass trace, each genome node in its own colour with its
// copies in shades and mirrored copies outlined, and the watchdog's stop when it stopped.
std::string ReplayPage(const v1::Replay& replay);

}  // namespace ero::web
