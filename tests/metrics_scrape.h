// Prometheus scrapes of a server started with --metrics, for the tests that read its counters.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <cmath>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "tests/process_helpers.h"

namespace ero::proc {

// One scrape, as Prometheus reads it: "name{labels}" -> value, comments left out. A series
// asked for and absent fails the test (and reads NaN, which no comparison passes).
struct Scraped {
  std::map<std::string, double> values;
  double operator[](const std::string& series) const {
    const auto it = values.find(series);
    if (it == values.end()) {
      ADD_FAILURE() << "no series " << series;
      return std::nan("");
    }
    return it->second;
  }
};

inline Scraped Scrape(const std::string& url) {
  const std::regex parts(R"(http://([^:/]+):([0-9]+)(/.*))");
  std::smatch m;
  EXPECT_TRUE(std::regex_match(url, m, parts)) << url;
  httplib::Client client(m[1].str(), std::stoi(m[2].str()));
  const auto response = client.Get(m[3].str());
  Scraped scraped;
  std::map<std::string, double>& values = scraped.values;
  if (!response || response->status != 200) {
    ADD_FAILURE() << "scrape of " << url << " failed";
    return scraped;
  }
  EXPECT_THAT(response->get_header_value("Content-Type"), ::testing::HasSubstr("text/plain"));
  std::istringstream lines(response->body);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t space = line.rfind(' ');
    values[line.substr(0, space)] = std::stod(line.substr(space + 1));
  }
  return scraped;
}

// The metrics URL a server started with --metrics logs ("" when it logged none).
inline std::string MetricsUrl(const Server& server) {
  std::smatch m;
  const std::string log = server.log();
  return std::regex_search(log, m, std::regex(R"(metrics at (http://\S+/metrics))")) ? m[1].str()
                                                                                     : "";
}

}  // namespace ero::proc
