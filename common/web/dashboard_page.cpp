#include "web/dashboard_page.h"

#include "web/html.h"
#include "web/web_assets.h"

namespace ero::web {

std::string DashboardPage() {
  std::string page;
  page += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += "<title>ERO dashboard</title>\n<style>\n";
  page += Css();
  page += "</style>\n";
  page += ErrorCollectorScript();
  page += "</head>\n<body class=\"ero-report-page\">\n<div id=\"ero-dashboard\"></div>\n";
  page += InlineScripts({ChartJs(), ThreeJs(), OrbitControlsJs(), ReplayJs(), ChartsJs(),
                         DashboardJs()});
  page += "<script>\nwindow.eroDashboard = "
          "EroDashboard.mount(document.getElementById('ero-dashboard'));\n</script>\n"
          "</body>\n</html>\n";
  return page;
}

}  // namespace ero::web
