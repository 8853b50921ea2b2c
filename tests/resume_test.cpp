// Issue 14: `ero run` and `ero experiment` as safe as the server. A run killed with SIGKILL at
// random moments, again and again, and started again each time, ends with the folder an
// undisturbed run writes, byte for byte; Ctrl-C stops it with its state kept and says how to go
// on; what a folder holds decides what a run does with it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <sstream>
#include <thread>

#include "client/commands/run_command.h"
#include "client/commands/run_folder.h"
#include "tests/process_helpers.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;
using proc::Folder;
using proc::Process;
using proc::Scratch;
using proc::WriteSpec;

const char* kSpec = R"(name: "killed" population_size: 40 generations: 10
                       initial_population: RANDOM evaluation { seconds: 6 })";

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

struct Kills {
  int landed = 0;   // kills of a process still running
  int resumed = 0;  // starts that went on from a generation after 0
  int starts = 0;
};

// Starts `argv` again and again, killing it with SIGKILL after a random part of `undisturbed`
// seconds, until a start runs to its end by itself (or `max_kills` have landed; the start after
// them runs to its end). The delays come from a fixed seed: a failure can be rerun as it was.
// `undisturbed` is one measurement on a machine whose load varies from moment to moment: where
// a start ends by itself before `kMinKills` kills have landed (the runs went faster than the
// measurement said), `out` is removed and the whole sequence begins again with delays half as
// long, up to four times, so that the kills land in the run whatever the machine's speed then.
constexpr int kMinKills = 4;

Kills KillUntilDone(const std::vector<std::string>& argv, const fs::path& dir,
                    const fs::path& out, double undisturbed, int max_kills) {
  std::mt19937 random(14);
  std::uniform_real_distribution<double> part(0.02, 0.35);
  Kills kills;
  for (int round = 0; round < 5; ++round, undisturbed /= 2) {
    fs::remove_all(out);
    kills = Kills{};
    int code = 0;
    std::string text;
    for (int start = 0; start <= max_kills; ++start) {
      const fs::path log = dir / ("start_" + std::to_string(start) + ".log");
      Process p(argv, log);
      ++kills.starts;
      bool ended = true;
      if (start < max_kills) {  // the last one runs to its end
        ended = proc::WaitUntil(
            part(random) * undisturbed, [&] { return p.Exited(); }, std::chrono::milliseconds(5));
        if (!ended) {
          p.Signal(SIGKILL);
          ++kills.landed;
        }
      }
      code = p.Wait();
      text = proc::Read(log);
      if (text.find("going on from generation") != std::string::npos) ++kills.resumed;
      if (ended) break;
    }
    EXPECT_EQ(code, 0) << text;
    if (kills.landed >= kMinKills) break;
    std::cout << "only " << kills.landed << " kills landed with delays of parts of "
              << undisturbed << " s; again with half that\n";
  }
  return kills;
}

TEST(ResumeTest, ARunKilledAtRandomMomentsGoesOnToTheFolderAnUndisturbedRunWrites) {
  const fs::path dir = Scratch("killed_run");
  const fs::path spec = WriteSpec(dir, "spec", kSpec);
  const auto start = std::chrono::steady_clock::now();
  const proc::Output undisturbed = proc::Ero(
      dir,
      {"run", spec.string(), "--out", (dir / "undisturbed").string(), "--threads", "2", "--quiet"});
  ASSERT_EQ(undisturbed.code, 0) << undisturbed.text;
  const double seconds = Seconds(start);

  const Kills kills = KillUntilDone(
      {ERO_BIN, "run", spec.string(), "--out", (dir / "killed").string(), "--threads", "2"}, dir,
      dir / "killed", seconds, 20);
  std::cout << "undisturbed " << seconds << " s; " << kills.starts << " starts, " << kills.landed
            << " killed, " << kills.resumed << " went on from a checkpoint\n";
  EXPECT_GE(kills.landed, kMinKills);
  EXPECT_GE(kills.resumed, 2);
  // Byte for byte, and no state left behind.
  EXPECT_EQ(Folder(dir / "killed"), Folder(dir / "undisturbed"));
  EXPECT_FALSE(fs::exists(dir / "killed" / ".ero"));
}

TEST(ResumeTest, AnExperimentKilledAtRandomMomentsGoesOnWithoutRunningFinishedSeedsAgain) {
  const fs::path dir = Scratch("killed_experiment");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "e" population_size: 24 generations: 6
                                                   initial_population: RANDOM
                                                   evaluation { seconds: 5 })");
  const std::vector<std::string> args{"experiment", spec.string(), "--seeds",
                                      "3",          "--threads",   "2"};
  std::vector<std::string> undisturbed_args = args;
  undisturbed_args.insert(undisturbed_args.end(), {"--out", (dir / "undisturbed").string()});
  const auto start = std::chrono::steady_clock::now();
  const proc::Output undisturbed = proc::Ero(dir, undisturbed_args);
  ASSERT_EQ(undisturbed.code, 0) << undisturbed.text;
  const double seconds = Seconds(start);

  std::vector<std::string> argv{ERO_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--out", (dir / "killed").string()});
  const Kills kills = KillUntilDone(argv, dir, dir / "killed", seconds, 20);
  std::cout << "undisturbed " << seconds << " s; " << kills.starts << " starts, " << kills.landed
            << " killed, " << kills.resumed << " went on from a checkpoint\n";
  EXPECT_GE(kills.landed, kMinKills);
  EXPECT_EQ(Folder(dir / "killed"), Folder(dir / "undisturbed"));
  // Once finished, a start again reads every seed back.
  const proc::Output again = proc::Ero(dir, [&] {
    std::vector<std::string> a = args;
    a.insert(a.end(), {"--out", (dir / "killed").string()});
    return a;
  }());
  EXPECT_EQ(again.code, 0) << again.text;
  for (const char* seed :
       {"e seed 1: finished in", "e seed 2: finished in", "e seed 3: finished in"}) {
    EXPECT_THAT(again.text, HasSubstr(seed));
  }
}

// Ctrl-C: exit 130 with the way on; the folder says it is unfinished and `ero simulate
// --project` works on what is there; the same command goes on and ends as an undisturbed run.
TEST(ResumeTest, CtrlCStopsWithTheStateKeptAndTheSameCommandGoesOn) {
  const fs::path dir = Scratch("ctrl_c");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "c" population_size: 60 generations: 40
                                                   initial_population: RANDOM
                                                   evaluation { seconds: 8 })");
  const fs::path folder = dir / "run";
  const std::vector<std::string> argv{ERO_BIN,     "run", spec.string(), "--out", folder.string(),
                                      "--threads", "2"};
  {
    Process p(argv, dir / "first.log");
    ASSERT_TRUE(
        proc::WaitUntil(120.0, [&] { return fs::exists(folder / "best" / "gen_0001.json"); }));
    p.Signal(SIGINT);
    EXPECT_EQ(p.Wait(), 130);
  }
  const std::string first = proc::Read(dir / "first.log");
  EXPECT_THAT(first, HasSubstr("error: interrupted in generation "));
  EXPECT_THAT(first,
              HasSubstr(folder.string() + " keeps the run's state: the same command goes on"));
  EXPECT_EQ(InspectFolder(folder), FolderContents::kUnfinished);
  EXPECT_TRUE(fs::exists(folder / ".ero" / "state.db"));
  EXPECT_FALSE(fs::exists(folder / "final_population.json"));
  const proc::Output simulated = proc::Ero(
      dir,
      {"simulate", (folder / "best" / "gen_0001.json").string(), "--project", folder.string()});
  EXPECT_EQ(simulated.code, 0) << simulated.text;
  EXPECT_THAT(simulated.text, HasSubstr("reproduced exactly"));
  const proc::Output reported = proc::Ero(
      dir, {"report", folder.string(), "-o", (dir / "report.html").string(), "--replays", "0"});
  EXPECT_EQ(reported.code, 0) << reported.text;
  EXPECT_THAT(reported.text, HasSubstr(folder.string() + " holds an unfinished run ("));
  EXPECT_THAT(reported.text, HasSubstr(" of 40 generations)"));

  // Another spec on it is refused, naming the difference; the same spec goes on.
  const proc::Output other =
      proc::Ero(dir, {"run", spec.string(), "--out", folder.string(), "--generations", "41"});
  EXPECT_EQ(other.code, 2) << other.text;
  EXPECT_THAT(other.text,
              HasSubstr("holds an unfinished run of another spec (generations: 40 → 41)"));
  const proc::Output resumed = proc::Ero(
      dir, {"run", spec.string(), "--out", folder.string(), "--threads", "2", "--resume"});
  EXPECT_EQ(resumed.code, 0) << resumed.text;
  EXPECT_THAT(resumed.text,
              HasSubstr(folder.string() + " holds this run unfinished: going on from generation "));
  EXPECT_EQ(InspectFolder(folder), FolderContents::kFinished);
  const proc::Output undisturbed =
      proc::Ero(dir, {"run", spec.string(), "--out", (dir / "undisturbed").string(), "--quiet"});
  ASSERT_EQ(undisturbed.code, 0) << undisturbed.text;
  EXPECT_EQ(Folder(folder), Folder(dir / "undisturbed"));
}

// What a folder holds decides: a run without its state cannot go on and says so; --overwrite
// starts it again; a folder that is no run's is never written into.
TEST(ResumeTest, AFolderWithoutItsStateIsRefusedByNameAndOverwriteStartsAgain) {
  const fs::path dir = Scratch("no_state");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "n" population_size: 10 generations: 3
                                                   evaluation { seconds: 2 })");
  RunArgs args;
  args.spec_path = spec.string();
  args.out = (dir / "run").string();
  args.quiet = true;
  std::ostringstream out, err;
  ASSERT_EQ(RunProject(args, out, err), 0) << err.str();
  const auto finished = Folder(dir / "run");
  // As a run stopped under ERO 0.1 left it: no final population, no state.
  fs::remove(dir / "run" / "final_population.json");
  EXPECT_EQ(InspectFolder(dir / "run"), FolderContents::kUnresumable);
  std::ostringstream err2;
  EXPECT_EQ(RunProject(args, out, err2), 2);
  EXPECT_THAT(err2.str(), HasSubstr("did not finish and has no state to go on from"));
  EXPECT_THAT(err2.str(), HasSubstr("pass --overwrite to start it again"));
  EXPECT_FALSE(fs::exists(dir / "run" / ".ero"));  // nothing written into it
  args.overwrite = true;
  std::ostringstream err3;
  ASSERT_EQ(RunProject(args, out, err3), 0) << err3.str();
  EXPECT_EQ(Folder(dir / "run"), finished);
  // --resume with nothing to resume.
  args.overwrite = false;
  args.resume = true;
  args.out = (dir / "new").string();
  std::ostringstream err4;
  EXPECT_EQ(RunProject(args, out, err4), 2);
  EXPECT_THAT(err4.str(), HasSubstr("--resume: " + args.out + " holds no unfinished run"));
  EXPECT_FALSE(fs::exists(dir / "new" / ".ero"));
}

}  // namespace
}  // namespace ero
