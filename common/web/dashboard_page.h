// The live dashboard's page (docs/dashboard.md): Chart.js and our scripts inlined; it reads the
// server's /api/ endpoints and event stream. Pure.
#pragma once

#include <string>

namespace ero::web {

std::string DashboardPage();

}  // namespace ero::web
