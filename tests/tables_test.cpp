// Issue 14: tables that stay aligned (worker ids of 12 digits once broke `ero workers`).
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "client/commands/remote_commands.h"

namespace ero {
namespace {

TEST(TablesTest, WorkersStayAlignedWithTwelveDigitIdsAndLongNames) {
  v1::ListWorkersResponse response;
  for (const auto& [id, name] : std::vector<std::pair<std::uint64_t, std::string>>{
           {7, "a"}, {123456789012, "node-17.cluster.example.org/worker-3"}, {42, "b"}}) {
    v1::WorkerInfo& w = *response.add_workers();
    w.set_id(id);
    w.set_name(name);
    w.set_threads(16);
    w.set_tasks_done(id % 1000);
  }
  std::istringstream table(WorkersTable(response));
  std::vector<std::string> lines;
  for (std::string line; std::getline(table, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u);
  // Every column ends where the header's does.
  for (const char* column : {"threads", "in flight", "done", "connected"}) {
    const std::size_t end = lines[0].find(column) + std::string(column).size();
    for (std::size_t i = 1; i < lines.size(); ++i) {
      ASSERT_GT(lines[i].size(), end) << lines[i];
      EXPECT_NE(lines[i][end - 1], ' ') << column << " in\n" << lines[0] << "\n" << lines[i];
      EXPECT_EQ(lines[i][end], ' ') << column << " in\n" << lines[0] << "\n" << lines[i];
    }
  }
  EXPECT_EQ(lines[2].find("123456789012"), 0u);
  EXPECT_NE(lines[2].find("node-17.cluster.example.org/worker-3"), std::string::npos);
}

}  // namespace
}  // namespace ero
