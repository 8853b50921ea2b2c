// The 3D replay of one creature as a web page (docs/replay.md): the viewer (assets/replay.js,
// on three.js) with the replay's data, in one HTML file that opens offline in any browser.
// Pure functions of the replay.
#pragma once

#include <string>
#include <string_view>

#include "ero/v1/replay.pb.h"

namespace ero::web {

// What makes `replay` unplayable — frames, poses and centre of mass of different lengths,
// a part that hangs from no earlier part, a number that is not finite — or empty when it holds
// together. A replay from elsewhere (a worker) is checked before it is shown.
std::string ReplayProblem(const v1::Replay& replay);

// The replay as the viewer reads it: one JSON object, {"replay": the message without its
// packed arrays (proto field names), "time", "poses", "centre_of_mass": each the array's
// little-endian float32 bytes in base64}.
std::string ReplayData(const v1::Replay& replay);

// A page that plays `replay`: play/pause, speed, time slider, a camera that follows the
// creature or stays, the centre-of-mass trace, each genome node in its own colour with its
// copies in shades and mirrored copies outlined, and the watchdog's stop when it stopped.
std::string ReplayPage(const v1::Replay& replay);

}  // namespace ero::web
