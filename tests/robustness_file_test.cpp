#include "server/project/robustness_file.h"

#include <gtest/gtest.h>

#include "common/genome/genome_proto.h"
#include "common/io/csv.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "ero/v1/results.pb.h"
#include "server/project/results_writer.h"
#include "tests/test_files.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

CheckReport Checked(int generation, double fitness, double robust) {
  CheckReport r;
  r.generation = generation;
  r.id = static_cast<std::uint64_t>(10 + generation);
  r.fitness = fitness;
  r.substeps = 16;
  r.checked = true;
  r.robust_fitness = robust;
  r.alarm = robust < 0.9 * fitness;
  return r;
}

TEST(RobustnessFileTest, RowsAreWrittenInGenerationOrderWhateverOrderTheyCome) {
  const auto dir = proc::Scratch("robustness_order");
  auto file = RobustnessFile::Create(dir);
  ASSERT_TRUE(file.ok()) << file.status().message();
  // Generation 1's check comes before generation 0's; 2's is given up.
  ASSERT_TRUE((*file)->Write(Checked(1, 4.0, 1.0)).ok());
  EXPECT_EQ(CsvTable::Read(dir / "robustness.csv")->rows(), 0) << "1 waits for 0";
  ASSERT_TRUE((*file)->Write(Checked(0, 2.0, 2.0)).ok());
  CheckReport lost = Checked(2, 3.0, 0.0);
  lost.checked = false;
  lost.error = "no check after 3 attempts: its lease ran out, twice";
  ASSERT_TRUE((*file)->Write(lost).ok());
  ASSERT_TRUE((*file)->Write(Checked(1, 4.0, 1.0)).ok()) << "a repeat is passed over";
  const auto table = CsvTable::Read(dir / "robustness.csv");
  ASSERT_TRUE(table.ok()) << table.status().message();
  ASSERT_EQ(table->rows(), 3);
  EXPECT_EQ(*table->Numbers("generation"), (std::vector<double>{0, 1, 2}));
  const int kept = *table->Column("kept");
  const int alarm = *table->Column("alarm");
  const int robust = *table->Column("robust_fitness");
  const int note = *table->Column("note");
  EXPECT_EQ(table->Cell(0, kept), "1");
  EXPECT_EQ(table->Cell(1, kept), "0.25");
  EXPECT_EQ(table->Cell(1, alarm), "1");
  EXPECT_EQ(table->Cell(2, robust), "");
  EXPECT_EQ(table->Cell(2, note), "not checked: no check after 3 attempts: its lease ran out; twice");
}

TEST(RobustnessFileTest, AResumedFileKeepsTheGenerationsFinishedAndAsksForTheRest) {
  const auto dir = proc::Scratch("robustness_resume");
  std::filesystem::create_directories(dir / "best");
  // Generations 0..3 finished; the checks of 0 and 1 written, 3's row left by a run that went
  // further before the stop, and a row cut short.
  {
    auto file = RobustnessFile::Create(dir);
    ASSERT_TRUE(file.ok());
    for (int g : {0, 1}) ASSERT_TRUE((*file)->Write(Checked(g, 2.0, 2.0)).ok());
  }
  {
    std::ofstream append(dir / "robustness.csv", std::ios::app);
    append << "2,12,2,16,2,1,0,\n3,13,2,";
  }
  for (int g = 0; g < 4; ++g) {
    v1::IndividualRecord record;
    record.set_id(static_cast<std::uint64_t>(20 + g));
    record.set_fitness(1.5 + g);
    record.set_seed(7);
    record.set_learning_seed(8);
    *record.mutable_genome() = ToProto(testing::Flapper());
    ASSERT_TRUE(WriteTextFileAtomically(dir / "best" / BestFileName(g), ToJson(record, true)).ok());
  }
  // Resumed with 2 generations finished: generation 2's row goes (it is done again), the cut one too.
  auto resumed = RobustnessFile::Resume(dir, 2);
  ASSERT_TRUE(resumed.ok()) << resumed.status().message();
  ASSERT_NE(*resumed, nullptr);
  EXPECT_EQ(CsvTable::Read(dir / "robustness.csv")->rows(), 2);
  EXPECT_TRUE((*resumed)->Unchecked(2)->empty());
  // With 4 finished, generations 2 and 3 are asked for, from their best/ records.
  auto later = RobustnessFile::Resume(dir, 4);
  ASSERT_TRUE(later.ok());
  const auto unchecked = (*later)->Unchecked(4);
  ASSERT_TRUE(unchecked.ok()) << unchecked.status().message();
  ASSERT_EQ(unchecked->size(), 2u);
  EXPECT_EQ((*unchecked)[0].generation, 2);
  EXPECT_EQ((*unchecked)[0].id, 22u);
  EXPECT_EQ((*unchecked)[0].fitness, 3.5);
  EXPECT_EQ((*unchecked)[0].seed, EvaluationSeed(7, 8));
  EXPECT_EQ((*unchecked)[0].genome, testing::Flapper());
  // A folder without the file: a run that checks nothing.
  const auto none = proc::Scratch("robustness_none");
  auto absent = RobustnessFile::Resume(none, 3);
  ASSERT_TRUE(absent.ok());
  EXPECT_EQ(*absent, nullptr);
}

}  // namespace
}  // namespace ero
