#include "server/state/state_db.h"

#include <sqlite3.h>

#include <filesystem>
#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/project/project.h"
#include "server/project/project_checkpoint.h"
#include "tests/test_files.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  return proc::Scratch("state_db_" + name) / "1.db";
}

v1::ProjectSpec Spec() {
  v1::ProjectSpec spec;
  spec.set_name("stored");
  spec.set_population_size(5);
  return spec;
}

v1::ProjectCheckpoint Checkpoint(int tasks) {
  v1::ProjectCheckpoint c;
  c.set_format(1);
  c.set_tasks_finished(static_cast<std::uint64_t>(tasks));
  c.mutable_project()->mutable_evolution()->set_next_id(1);
  return c;
}

void Sql(const fs::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
}

TEST(StateDbTest, KeepsTheSpecTheStateAndTheNewestCheckpoints) {
  const fs::path path = Fresh("keeps");
  {
    auto db = StateDb::Create(path, Spec(), 1234.5);
    ASSERT_TRUE(db.ok()) << db.status().message();
    EXPECT_TRUE((*db)->UsableCheckpoints()->checkpoints.empty());
    for (int g = 0; g < 5; ++g) ASSERT_TRUE((*db)->SaveCheckpoint(g, Checkpoint(g * 10)).ok());
    ASSERT_TRUE((*db)->SetState(v1::PROJECT_PAUSED).ok());
  }
  auto db = StateDb::Open(path);
  ASSERT_TRUE(db.ok()) << db.status().message();
  EXPECT_EQ((*db)->spec().name(), "stored");
  EXPECT_EQ((*db)->submitted_unix(), 1234.5);
  EXPECT_EQ((*db)->state(), v1::PROJECT_PAUSED);
  const auto usable = (*db)->UsableCheckpoints();
  ASSERT_TRUE(usable.ok());
  EXPECT_TRUE(usable->damage.empty());
  // Only the newest kKept stay, newest first.
  ASSERT_EQ(usable->checkpoints.size(), static_cast<std::size_t>(StateDb::kKept));
  EXPECT_EQ(usable->checkpoints[0].first, 4);
  EXPECT_EQ(usable->checkpoints[0].second.tasks_finished(), 40u);
  EXPECT_EQ(usable->checkpoints.back().first, 5 - StateDb::kKept);
}

TEST(StateDbTest, AnAlteredCheckpointIsSkippedForTheOneBefore) {
  const fs::path path = Fresh("altered");
  {
    auto db = StateDb::Create(path, Spec(), 0.0);
    ASSERT_TRUE(db.ok());
    ASSERT_TRUE((*db)->SaveCheckpoint(0, Checkpoint(5)).ok());
    ASSERT_TRUE((*db)->SaveCheckpoint(1, Checkpoint(10)).ok());
  }
  // One byte of the newest flipped, its digest left as it was.
  Sql(path, "UPDATE checkpoints SET data = CAST(X'00' AS BLOB) || substr(data, 2) WHERE generation = 1");
  auto db = StateDb::Open(path);
  ASSERT_TRUE(db.ok());
  const auto usable = (*db)->UsableCheckpoints();
  ASSERT_TRUE(usable.ok()) << usable.status().message();
  ASSERT_EQ(usable->checkpoints.size(), 1u);
  EXPECT_EQ(usable->checkpoints[0].first, 0);
  ASSERT_EQ(usable->damage.size(), 1u);
  EXPECT_THAT(usable->damage[0], HasSubstr("generation 1"));
  // With every checkpoint damaged, nothing is silently reset: an error.
  Sql(path, "UPDATE checkpoints SET digest = digest + 1");
  const auto none = (*StateDb::Open(path))->UsableCheckpoints();
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(none.status().message(), HasSubstr("no usable checkpoint"));
}

TEST(StateDbTest, TruncatedOrForeignFilesAreDataLossNamingTheFile) {
  const fs::path path = Fresh("truncated");
  {
    auto db = StateDb::Create(path, Spec(), 0.0);
    ASSERT_TRUE(db.ok());
    ASSERT_TRUE((*db)->SaveCheckpoint(0, Checkpoint(5)).ok());
  }
  fs::resize_file(path, fs::file_size(path) / 3);
  const auto truncated = StateDb::Open(path);
  if (truncated.ok()) {
    // SQLite may open what is left; then the checkpoints or the spec cannot be read.
    EXPECT_FALSE((*truncated)->UsableCheckpoints().ok() && (*truncated)->spec().name() == "stored");
  } else {
    EXPECT_EQ(truncated.status().code(), StatusCode::kDataLoss);
    EXPECT_THAT(truncated.status().message(), HasSubstr(path.string()));
  }
  std::ofstream(path, std::ios::trunc) << "this is not a database, not at all, just words";
  const auto foreign = StateDb::Open(path);
  ASSERT_FALSE(foreign.ok());
  EXPECT_EQ(foreign.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(foreign.status().message(), HasSubstr(path.string()));
  EXPECT_EQ(StateDb::Open(path.parent_path() / "none.db").status().code(), StatusCode::kDataLoss);
}

TEST(ProjectCheckpointTest, AProjectStateSurvivesItsProtoForm) {
  ProjectOptions options;
  options.evolution.population_size = 6;
  options.evolution.initial = InitialPopulation::kRandom;
  Project project(options);
  ProjectState state = project.State();
  state.archive = {Eigen::Vector3d(1, 2, 3)};
  state.visited = {{1, -2, 3}, {4, 5, -6}};
  state.best_so_far = 12.5;
  const v1::SavedProject proto = ToProto(state);
  const auto back = FromProto(proto, options.evolution.neat.limits);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(ToProto(*back).SerializeAsString(), proto.SerializeAsString());
  EXPECT_EQ(back->evolution.population.size(), 6u);
  EXPECT_EQ(back->visited, state.visited);
  EXPECT_EQ(back->best_so_far, 12.5);
  // A best fitness that no evaluation gives is refused.
  v1::SavedProject nan = proto;
  nan.set_best_so_far(std::nan(""));
  EXPECT_THAT(FromProto(nan, options.evolution.neat.limits).status().message(),
              HasSubstr("best_so_far"));
  // A species member out of range is found, not trusted.
  v1::SavedProject bad = proto;
  bad.mutable_evolution()->mutable_species(0)->add_members(99);
  const auto refused = FromProto(bad, options.evolution.neat.limits);
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(refused.status().message(), HasSubstr("members"));
}

}  // namespace
}  // namespace ero
