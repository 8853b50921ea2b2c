// The pages in real headless Chromium (tests/browser.h): they load without a console error, and
// the 3D canvas draws the creature and changes as the replay plays.
#include <filesystem>
#include <sstream>

#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "browser.h"
#include "commands/view_command.h"
#include "ero/v1/replay.pb.h"
#include "io/proto_json.h"
#include "test_files.h"

namespace ero {
namespace {

namespace fs = std::filesystem;
using proc::Read;
using proc::Scratch;

const std::string kPaddler = std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json";

TEST(BrowserTest, TheCreaturePageDrawsTheCreatureAndPlaysIt) {
  ASSERT_TRUE(browser::ChromiumFound())
      << browser::Chromium() << " not found: the browser tests need Chromium "
      << "(scripts/setup.sh --test installs it; ERO_CHROMIUM names another binary)";
  const fs::path dir = Scratch("browser_creature");
  ViewArgs view;
  view.genome_path = kPaddler;
  view.evaluation.seconds = 6.0;
  view.output = (dir / "paddler.html").string();
  view.replay_path = (dir / "paddler.json").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunView(view, out, err), 0) << err.str();
  v1::Replay replay;
  ASSERT_TRUE(ParseJson(Read(dir / "paddler.json"), &replay).ok());

  const std::string dom = browser::DumpDom("file://" + view.output + "#selftest", dir);
  const std::string json = browser::PreText(dom, "ero-selftest");
  ASSERT_FALSE(json.empty()) << "no self-test in the page; Chromium said:\n"
                             << Read(dir / "chromium.log").substr(0, 4000);
  google::protobuf::Struct report;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &report).ok()) << json;
  const auto& f = report.fields();
  EXPECT_EQ(f.at("errors").list_value().values_size(), 0) << json;
  EXPECT_EQ(f.at("frames").number_value(), replay.time_size());
  EXPECT_EQ(f.at("parts").number_value(), replay.parts_size());
  // The creature covers part of the canvas, and moves between the first and middle frames.
  const double pixels = f.at("pixels").number_value();
  EXPECT_GT(f.at("creature_pixels").number_value(), 0.005 * pixels) << json;
  EXPECT_LT(f.at("creature_pixels").number_value(), 0.9 * pixels) << json;
  EXPECT_GT(f.at("changed_pixels").number_value(), 0.001 * pixels) << json;
  // The page's last centre of mass is the replay's.
  const auto& last = f.at("last_centre_of_mass").list_value();
  ASSERT_EQ(last.values_size(), 3);
  const int n = replay.centre_of_mass_size();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(last.values(a).number_value(), replay.centre_of_mass(n - 3 + a), 1e-6);
  }
}

}  // namespace
}  // namespace ero
