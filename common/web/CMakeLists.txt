# The browser side of ERO's pages (docs/replay.md): three.js and Chart.js from Debian's packages
# (libjs-three, libjs-chart.js; scripts/setup.sh installs them) and our own viewer, embedded in
# the binaries so every page is one file that opens offline.
find_file(ERO_THREE_JS three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
find_file(ERO_ORBIT_CONTROLS_JS OrbitControls.js
  PATHS /usr/share/javascript/three/examples/js/controls NO_DEFAULT_PATH)
find_file(ERO_CHART_JS chart.min.js PATHS /usr/share/javascript/chart.js NO_DEFAULT_PATH)
foreach(asset ERO_THREE_JS ERO_ORBIT_CONTROLS_JS ERO_CHART_JS)
  if(NOT ${asset})
    message(FATAL_ERROR "${asset} not found: install libjs-three and libjs-chart.js (scripts/setup.sh)")
  endif()
endforeach()

set(ERO_WEB_ASSETS
  ${ERO_THREE_JS} ${ERO_ORBIT_CONTROLS_JS} ${ERO_CHART_JS}
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/replay.js
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/charts.js
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/dashboard.js
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/ero.css)
set_source_files_properties(web_assets.cpp PROPERTIES
  OBJECT_DEPENDS "${ERO_WEB_ASSETS}"
  COMPILE_DEFINITIONS "ERO_THREE_JS=\"${ERO_THREE_JS}\";ERO_ORBIT_CONTROLS_JS=\"${ERO_ORBIT_CONTROLS_JS}\";ERO_CHART_JS=\"${ERO_CHART_JS}\";ERO_REPLAY_JS=\"${CMAKE_CURRENT_SOURCE_DIR}/assets/replay.js\";ERO_CHARTS_JS=\"${CMAKE_CURRENT_SOURCE_DIR}/assets/charts.js\";ERO_REPORT_JS=\"${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js\";ERO_DASHBOARD_JS=\"${CMAKE_CURRENT_SOURCE_DIR}/assets/dashboard.js\";ERO_CSS=\"${CMAKE_CURRENT_SOURCE_DIR}/assets/ero.css\"")

add_library(ero_web
  web_assets.cpp
  html.cpp
  replay_page.cpp
  report_page.cpp
  dashboard_page.cpp)
target_include_directories(ero_web PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_web
  PUBLIC ero_proto ero_io
  PRIVATE ero_io ero_warnings fmt::fmt)
