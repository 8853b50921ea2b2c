// The scripts and style sheet ERO's pages inline, embedded in the binary at build time
// (common/web/CMakeLists.txt names the files). Immutable; safe from any thread.
#pragma once

#include <string_view>

namespace ero::web {

std::string_view ThreeJs();             // three.js (libjs-three), defines THREE
std::string_view OrbitControlsJs();     // three.js's OrbitControls, THREE.OrbitControls
std::string_view ChartJs();             // Chart.js (libjs-chart.js), defines Chart
std::string_view ReplayJs();            // ours: EroReplay, the 3D replay player
std::string_view ChartsJs();            // ours: EroCharts, the run's graphs on Chart.js
std::string_view ReportJs();            // ours: EroReport, the report page
std::string_view DashboardJs();         // ours: EroDashboard, the live dashboard
std::string_view Css();                 // ours: the pages' style

}  // namespace ero::web
