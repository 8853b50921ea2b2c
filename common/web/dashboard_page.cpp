#include "common/web/dashboard_page.h"

#include "common/web/html.h"
#include "common/web/web_assets.h"

namespace ero::web {

std::string DashboardPage() {
  std::string page = PageStart("dashboard", "ero-report-page");
  page += "<div id=\"ero-dashboard\"></div>\n";
  page += InlineScripts({ChartJs(), ThreeJs(), OrbitControlsJs(), ReplayJs(), ChartsJs(),
                         ReportJs(), DashboardJs()});
  page += "<script>\nwindow.eroDashboard = "
          "EroDashboard.mount(document.getElementById('ero-dashboard'));\n</script>\n"
          "</body>\n</html>\n";
  return page;
}

}  // namespace ero::web
