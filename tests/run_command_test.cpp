#include "client/commands/run_command.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_files.h"

#include "client/commands/local_run.h"
#include "client/commands/simulate_command.h"
#include "common/io/file.h"
#include "common/spec/spec_text.h"
#include "server/project/project_spec.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;
using proc::Folder;
using proc::Scratch;
using proc::WriteSpec;



const char* kTinySpec = R"(
  name: "tiny"
  population_size: 16
  generations: 3
  evaluation { seconds: 4 }
)";


TEST(RunCommandTest, OneThreadOrThreeGiveTheSameResultsFolder) {
  const fs::path dir = Scratch("threads");
  const fs::path spec = WriteSpec(dir, "spec", kTinySpec);
  std::ostringstream out, err;
  RunArgs args;
  args.spec_path = spec.string();
  args.quiet = true;
  args.threads = 1;
  args.out = (dir / "one").string();
  ASSERT_EQ(RunProject(args, out, err), 0) << err.str();
  args.threads = 3;
  args.out = (dir / "three").string();
  ASSERT_EQ(RunProject(args, out, err), 0) << err.str();
  const auto one = Folder(dir / "one");
  const auto three = Folder(dir / "three");
  EXPECT_EQ(one, three);
  // The folder holds what it should.
  for (const char* file : {"spec.txtpb", "generations.csv", "individuals.csv", "species.csv",
                           "final_population.json", "best/gen_0000.json", "best/gen_0002.json"}) {
    EXPECT_TRUE(one.count(file)) << file;
  }
  // A header and one row per generation; a header and one row per individual and generation.
  EXPECT_EQ(std::count(one.at("generations.csv").begin(), one.at("generations.csv").end(), '\n'), 4);
  EXPECT_EQ(std::count(one.at("individuals.csv").begin(), one.at("individuals.csv").end(), '\n'),
            1 + 16 * 3);
}

TEST(RunCommandTest, SimulateReproducesTheRecordedFitness) {
  const fs::path dir = Scratch("reproduce");
  const fs::path spec = WriteSpec(dir, "spec", kTinySpec);
  std::ostringstream out, err;
  RunArgs args;
  args.spec_path = spec.string();
  args.quiet = true;
  args.out = (dir / "run").string();
  ASSERT_EQ(RunProject(args, out, err), 0) << err.str();
  for (const char* best : {"best/gen_0000.json", "best/gen_0002.json"}) {
    SimulateArgs sim;
    sim.genome_paths = {(dir / "run" / best).string()};
    sim.project = (dir / "run").string();
    std::ostringstream sout;
    EXPECT_EQ(RunSimulate(sim, sout, err), 0) << sout.str() << err.str();
    EXPECT_THAT(sout.str(), HasSubstr("reproduced exactly"));
  }
}

TEST(RunCommandTest, SimulateUsesTheProjectsGenomeLimits) {
  // Genomes may exceed the default limits when the spec widens them.
  const fs::path dir = Scratch("limits");
  const fs::path spec = WriteSpec(dir, "spec", R"(
    population_size: 16
    generations: 2
    initial_population: RANDOM
    evaluation { seconds: 2 validity { max_part_side: 3.0 } }
    limits { max_side: 2.0 }
    creature_generation { min_side: 1.2 max_side: 2.0 }
  )");
  std::ostringstream out, err;
  RunArgs args;
  args.spec_path = spec.string();
  args.quiet = true;
  args.out = (dir / "run").string();
  ASSERT_EQ(RunProject(args, out, err), 0) << err.str();
  SimulateArgs sim;
  sim.genome_paths = {(dir / "run" / "best" / "gen_0001.json").string()};
  std::ostringstream without;
  EXPECT_EQ(RunSimulate(sim, without, err), 2);  // default limits: sides above 1 m
  EXPECT_THAT(err.str(), HasSubstr("size"));
  sim.project = (dir / "run").string();
  std::ostringstream with;
  EXPECT_EQ(RunSimulate(sim, with, err), 0) << with.str();
  EXPECT_THAT(with.str(), HasSubstr("reproduced exactly"));
}

TEST(RunCommandTest, OverridesAndErrors) {
  const fs::path dir = Scratch("run_errors");
  const fs::path spec = WriteSpec(dir, "spec", kTinySpec);
  RunArgs args;
  args.spec_path = spec.string();
  args.quiet = true;
  args.out = (dir / "run").string();
  args.overrides.generations = 1;
  args.overrides.seed = 9;
  args.overrides.algorithm = "ga";
  std::ostringstream out, err;
  ASSERT_EQ(RunProject(args, out, err), 0) << err.str();
  const std::string as_run = *ReadTextFile(dir / "run" / "spec.txtpb");
  EXPECT_THAT(as_run, HasSubstr("generations: 1"));
  EXPECT_THAT(as_run, HasSubstr("seed: 9"));
  EXPECT_THAT(as_run, HasSubstr("algorithm: STANDARD_GA"));
  EXPECT_THAT(as_run, HasSubstr("initial_population: RANDOM"));  // as Sims ran it
  // The folder now holds this run finished: nothing to run, and nothing changes; another spec
  // is refused unless --overwrite (exit 2, an unusable folder); --resume finds nothing to go on
  // with, and excludes --overwrite.
  const auto before = Folder(dir / "run");
  std::ostringstream again, err2;
  EXPECT_EQ(RunProject(args, again, err2), 0) << err2.str();
  EXPECT_THAT(again.str(), HasSubstr(args.out + " already holds this run, finished: nothing to run"));
  EXPECT_EQ(Folder(dir / "run"), before);
  args.overrides.seed = 10;
  EXPECT_EQ(RunProject(args, out, err2), 2);
  EXPECT_THAT(err2.str(), HasSubstr("already holds a finished run of another spec (seed: 9 → 10)"));
  args.overrides.seed = 9;
  args.resume = args.overwrite = true;
  std::ostringstream err7;
  EXPECT_EQ(RunProject(args, out, err7), 1);
  EXPECT_THAT(err7.str(), HasSubstr("--resume and --overwrite exclude each other"));
  args.overwrite = false;
  args.resume = true;
  std::ostringstream err6;
  EXPECT_EQ(RunProject(args, out, err6), 2);
  EXPECT_THAT(err6.str(), HasSubstr("--resume: " + args.out +
                                    " holds no unfinished run (its run is finished)"));
  args.resume = false;
  args.overwrite = true;
  EXPECT_EQ(RunProject(args, out, err2), 0);
  // Bad input.
  args.overrides.algorithm = "magic";
  std::ostringstream err3;
  EXPECT_EQ(RunProject(args, out, err3), 1);
  EXPECT_THAT(err3.str(), HasSubstr("--algorithm: unknown algorithm 'magic'"));
  args.overrides.algorithm.clear();
  args.spec_path = WriteSpec(dir, "spec", "population_size: 1").string();
  std::ostringstream err4;
  EXPECT_EQ(RunProject(args, out, err4), 2);
  EXPECT_THAT(err4.str(), HasSubstr("population_size"));
  args.spec_path = (dir / "missing.txtpb").string();
  std::ostringstream err5;
  EXPECT_EQ(RunProject(args, out, err5), 2);
  EXPECT_THAT(err5.str(), HasSubstr("missing.txtpb: no such file"));
}

// On a terminal a progress bar shows the generation in progress, overwritten in place (\r) and
// cleared before each generation's line; plain output has none.
TEST(RunCommandTest, ATerminalGetsAProgressBarWithinGenerations) {
  const fs::path dir = Scratch("tty");
  const fs::path spec = WriteSpec(dir, "spec", R"(
    name: "tty" population_size: 120 generations: 2 initial_population: RANDOM
    evaluation { seconds: 30 })");
  RunArgs args;
  args.spec_path = spec.string();
  args.threads = 1;
  args.out = (dir / "run").string();
  args.tty = true;
  std::ostringstream out, err;
  ASSERT_EQ(RunProject(args, out, err), 0) << err.str();
  EXPECT_THAT(out.str(), HasSubstr("/120 evaluations"));
  EXPECT_THAT(out.str(), HasSubstr("\rgen    0 ["));
  EXPECT_THAT(out.str(), HasSubstr("gen    1  best"));
  args.tty = false;
  args.overwrite = true;
  std::ostringstream plain;
  ASSERT_EQ(RunProject(args, plain, err), 0) << err.str();
  EXPECT_THAT(plain.str(), Not(HasSubstr("\r")));
}

// Issue 12: a run is not written into a folder that holds something else (it once wrote one
// into `/`), nor into a file; --threads past the bound is refused, not an abort.
TEST(RunCommandTest, ARunIsNotWrittenIntoAFolderOfSomethingElseAndThreadsAreBounded) {
  const fs::path dir = Scratch("out_checks");
  const fs::path spec = WriteSpec(dir, "spec", kTinySpec);
  fs::create_directories(dir / "busy");
  std::ofstream(dir / "busy" / "thesis.tex") << "mine";
  std::ofstream(dir / "file") << "a file";
  // Only a best/ folder, but of someone's own files (not what a run leaves before its spec).
  fs::create_directories(dir / "bests" / "best");
  std::ofstream(dir / "bests" / "best" / "notes.txt") << "mine";
  for (const fs::path& out_dir : {dir / "busy", dir / "file", dir / "bests"}) {
    std::ostringstream out, err;
    RunArgs args;
    args.spec_path = spec.string();
    args.out = out_dir.string();
    args.quiet = true;
    EXPECT_EQ(RunProject(args, out, err), 2) << out_dir;
    EXPECT_THAT(err.str(), HasSubstr(out_dir.string())) << err.str();
  }
  EXPECT_EQ(proc::Read(dir / "busy" / "thesis.tex"), "mine");
  EXPECT_EQ(proc::Read(dir / "bests" / "best" / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(dir / "busy" / "spec.txtpb"));
  EXPECT_FALSE(fs::exists(dir / "busy" / ".ero"));
  {
    // A dashboard address that cannot be served stops the run before its folder is made.
    std::ostringstream out, err;
    RunArgs args;
    args.spec_path = spec.string();
    args.out = (dir / "never").string();
    args.http = "not-an-address";
    EXPECT_EQ(RunProject(args, out, err), 1) << err.str();
    EXPECT_THAT(err.str(), HasSubstr("--http"));
    EXPECT_FALSE(fs::exists(dir / "never"));
  }
  std::ostringstream out, err;
  RunArgs args;
  args.spec_path = spec.string();
  args.out = (dir / "new").string();
  args.threads = 100000;
  EXPECT_EQ(RunProject(args, out, err), 1);
  EXPECT_THAT(err.str(), HasSubstr("--threads: must be in [1, 4096], got 100000"));
}

// Issue 12: a results file changed under a running project (here generations.csv cut short
// after generation 0) is found at the next write and named; the run stops rather than append
// after a gap.
TEST(RunCommandTest, AResultsFileChangedUnderTheRunIsFoundAndNamed) {
  const fs::path dir = Scratch("changed_under");
  const StatusOr<v1::ProjectSpec> spec = ParseSpec(kTinySpec);
  ASSERT_TRUE(spec.ok());
  const StatusOr<ProjectOptions> options = ProjectFromSpec(*spec);
  ASSERT_TRUE(options.ok());
  ThreadPool pool(2);
  const fs::path csv = dir / "run" / "generations.csv";
  const Progress cut = [&](const GenerationRecord& record, double) {
    if (record.generation == 0) fs::resize_file(csv, fs::file_size(csv) - 5);
  };
  const StatusOr<RunSummary> run = RunLocally(*options, dir / "run", FolderPolicy{}, pool, cut);
  ASSERT_FALSE(run.ok());
  EXPECT_THAT(std::string(run.status().message()), HasSubstr("generations.csv"));
  EXPECT_THAT(std::string(run.status().message()), HasSubstr("changed by something else"));
  EXPECT_EQ(RunExitCode(run.status()), 8);  // a run stopped on an error (README, "Exit codes")
  // And a best/ file removed under it.
  const fs::path best = dir / "again" / "best" / "gen_0000.json";
  const Progress remove = [&](const GenerationRecord& record, double) {
    if (record.generation == 0) fs::remove(best);
  };
  const StatusOr<RunSummary> again =
      RunLocally(*options, dir / "again", FolderPolicy{}, pool, remove);
  ASSERT_FALSE(again.ok());
  EXPECT_THAT(std::string(again.status().message()), HasSubstr("gen_0000.json: removed"));
}

}  // namespace
}  // namespace ero
