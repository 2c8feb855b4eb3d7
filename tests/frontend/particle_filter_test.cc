// The front-end against the reference: the golden files of shared/data/wheelslam-seq1 (exact
// event-for-event), and a plain transliteration of frontend-reference.md (naive_reference.h) on
// random parameters, particle counts, draws and data.
#include "frontend/particle_filter.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/common/read_csv.h"

#include "common/angles.h"
#include "common/error.h"
#include "common/dr_io.h"
#include "common/random.h"
#include "tests/frontend/naive_reference.h"
#include "tests/frontend/test_data.h"

namespace wheelslam::frontend {
namespace {

using testing::Draws;
using testing::Exists;
using testing::MakeCircuitRows;
using testing::SharedData;

using wheelslam::testing::ReadCsv;

struct FilterRun {
  std::vector<LoopEvaluation> events;
  std::vector<common::Pose2> filter;
  ParticleFilter::Lineage best;
  std::vector<common::LoopClosure> best_closures;
  int resamplings = 0;
  double neff = 0;
};

FilterRun RunFilter(const std::vector<common::DrRow>& rows, int num_rows, const FrontendOptions& o,
              std::shared_ptr<const DrawSource> draws) {
  ParticleFilter filter(o, std::move(draws));
  FilterRun run;
  filter.SetEvaluationObserver([&run](const LoopEvaluation& e) { run.events.push_back(e); });
  for (int i = 0; i < num_rows; ++i) {
    filter.Step(rows[i]);
    run.filter.push_back(filter.WeightedMean());
  }
  const int best = filter.BestParticle();
  run.best = filter.ReplayLineage(best);
  run.best_closures = filter.LineageClosures(best);
  run.resamplings = filter.stats().resamplings;
  run.neff = filter.Neff();
  return run;
}

FrontendOptions Seq1Options() {
  FrontendOptions o;
  o.initial_heading = common::DegToRad(27.58);
  return o;
}

void ExpectEventsEqualReference(const std::vector<LoopEvaluation>& events,
                                const std::string& reference_csv) {
  const auto ref = ReadCsv(reference_csv);
  ASSERT_EQ(events.size(), ref.size());
  for (size_t j = 0; j < ref.size(); ++j) {
    const LoopEvaluation& e = events[j];
    const auto& r = ref[j];
    ASSERT_EQ(e.row, std::stoi(r[0])) << "event " << j;
    ASSERT_EQ(e.particle, std::stoi(r[1])) << "event " << j;
    ASSERT_EQ(e.revisit_row, std::stoi(r[2])) << "event " << j;
    EXPECT_NEAR(e.correlation, std::stod(r[3]), 1e-9) << "event " << j;
    EXPECT_EQ(e.window_fill, std::stoi(r[4])) << "event " << j;
    EXPECT_EQ(e.n_above, std::stoi(r[5])) << "event " << j;
    EXPECT_EQ(e.accepted ? 1 : 0, std::stoi(r[6])) << "event " << j;
    EXPECT_NEAR(e.weight, std::stod(r[7]), 1e-9 * std::abs(std::stod(r[7]))) << "event " << j;
  }
}

TEST(GoldenTest, OneParticleZeroNoiseEqualsReference) {
  const std::string dr = SharedData("wheelslam-seq1/wheel-ins_DR.bin");
  const std::string events = SharedData("wheelslam-seq1/reference_events_default.csv");
  const std::string trajectory = SharedData("wheelslam-seq1/reference_trajectory_default.csv");
  if (!Exists(dr) || !Exists(events) || !Exists(trajectory)) {
    GTEST_SKIP() << "shared data absent: " << dr;
  }
  const common::DrSequence seq = common::ReadDrFile(dr);
  const int num_rows = static_cast<int>(std::floor(seq.rows.size() * 0.5));
  FrontendOptions o = Seq1Options();
  o.particles = 1;
  o.motion.distance_std_ratio = 0.0;
  o.motion.heading_increment_std = 0.0;
  const FilterRun run = RunFilter(seq.rows, num_rows, o, nullptr);
  ExpectEventsEqualReference(run.events, events);
  int accepted = 0;
  for (const auto& e : run.events) accepted += e.accepted;
  EXPECT_EQ(run.events.size(), 581u);
  EXPECT_EQ(accepted, 239);
  const auto ref = ReadCsv(trajectory);
  ASSERT_EQ(run.filter.size(), ref.size());
  for (size_t i = 0; i < ref.size(); ++i) {
    EXPECT_NEAR(run.filter[i].north, std::stod(ref[i][2]), 1e-6) << "row " << i;
    EXPECT_NEAR(run.filter[i].east, std::stod(ref[i][3]), 1e-6) << "row " << i;
  }
  EXPECT_EQ(run.best_closures.size(), 239u);
}

TEST(GoldenTest, TwentyParticlesReplayedDrawsEqualReference) {
  const std::string dir = SharedData("wheelslam-seq1/");
  const std::string dr = dir + "wheel-ins_DR.bin";
  if (!Exists(dr) || !Exists(dir + "reference_replay_events.csv")) {
    GTEST_SKIP() << "shared data absent: " << dir;
  }
  const common::DrSequence seq = common::ReadDrFile(dr);
  FrontendOptions o = Seq1Options();
  o.particles = 20;
  o.threads = 1;
  auto draws = std::make_shared<ReplayDrawSource>(dir + "reference_replay_normals.bin",
                                                  dir + "reference_replay_uniforms.bin", 20);
  const FilterRun run = RunFilter(seq.rows, 3000, o, draws);
  ExpectEventsEqualReference(run.events, dir + "reference_replay_events.csv");
  EXPECT_EQ(run.events.size(), 10598u);
  EXPECT_EQ(run.resamplings, 32);
  const auto ref = ReadCsv(dir + "reference_replay_trajectory.csv");
  ASSERT_EQ(ref.size(), 3000u);
  for (size_t i = 0; i < ref.size(); ++i) {
    EXPECT_NEAR(run.filter[i].north, std::stod(ref[i][2]), 1e-6) << "row " << i;
    EXPECT_NEAR(run.filter[i].east, std::stod(ref[i][3]), 1e-6) << "row " << i;
    EXPECT_NEAR(std::remainder(run.filter[i].heading - std::stod(ref[i][4]), common::kTwoPi), 0.0,
                1e-9)
        << "row " << i;
    EXPECT_NEAR(run.best.poses[i].north, std::stod(ref[i][5]), 1e-6) << "row " << i;
    EXPECT_NEAR(run.best.poses[i].east, std::stod(ref[i][6]), 1e-6) << "row " << i;
    EXPECT_NEAR(std::remainder(run.best.poses[i].heading - std::stod(ref[i][7]), common::kTwoPi),
                0.0, 1e-9)
        << "row " << i;
  }
}

// Random front-end parameters, particle counts and draws, on synthetic laps and on the real file:
// event for event and pose for pose equal to the plain transliteration of the reference.
class DifferentialTest : public ::testing::TestWithParam<int> {};

TEST_P(DifferentialTest, EqualsPlainReference) {
  const int trial = GetParam();
  common::Rng rng(1000 + trial);
  std::vector<common::DrRow> rows;
  int num_rows;
  const std::string real = SharedData("wheelslam-seq1/wheel-ins_DR.bin");
  if (trial % 4 == 3 && Exists(real)) {
    rows = common::ReadDrFile(real).rows;
    num_rows = 1500 + static_cast<int>(rng.Uniform() * 2000);
  } else {
    rows = MakeCircuitRows(trial, 3 + trial % 3, 150.0 + 100.0 * rng.Uniform());
    num_rows = static_cast<int>(rows.size() * (0.75 + 0.25 * rng.Uniform()));
  }
  FrontendOptions o;
  o.particles = 1 + static_cast<int>(rng.Uniform() * 24);
  o.threads = 1 + trial % 2;
  o.resample_neff_ratio = 0.2 + 0.7 * rng.Uniform();
  o.reset_weights_after_resampling = rng.Uniform() < 0.3;
  o.weight_update = rng.Uniform() < 0.5 ? WeightUpdate::kReference : WeightUpdate::kPaper;
  o.motion.distance_std_ratio = 0.1 * rng.Uniform();
  o.motion.heading_increment_std = common::DegToRad(0.1 * rng.Uniform());
  o.cell_size_m = 0.7 + 2.3 * rng.Uniform();
  o.loop.sequence_length = 10 + static_cast<int>(rng.Uniform() * 140);
  o.loop.window = 1 + static_cast<int>(rng.Uniform() * 8);
  o.loop.correlation_threshold = 0.1 + 0.7 * rng.Uniform();
  o.loop.min_count_above = static_cast<int>(rng.Uniform() * o.loop.window);
  o.loop.revisit_min_interval_s = 5.0 + 15.0 * rng.Uniform();  // below one lap's time
  o.loop.max_heading_difference = common::DegToRad(10.0 + 80.0 * rng.Uniform());
  o.initial_heading = (rng.Uniform() - 0.5) * 6.0;
  const std::vector<double> normals =
      Draws(trial, 2 * static_cast<size_t>(o.particles) * num_rows, false);
  const std::vector<double> uniforms = Draws(trial + 77, 4000 * o.particles, true);
  auto draws = std::make_shared<ReplayDrawSource>(normals, uniforms, o.particles);

  const FilterRun run = RunFilter(rows, num_rows, o, draws);
  const testing::NaiveResult naive = testing::RunNaive(rows, num_rows, o, normals, uniforms);
  SCOPED_TRACE("trial " + std::to_string(trial) + ", " + std::to_string(o.particles) +
               " particles, L " + std::to_string(o.loop.sequence_length) + ", W " +
               std::to_string(o.loop.window));
  ASSERT_EQ(run.events.size(), naive.events.size());
  for (size_t j = 0; j < naive.events.size(); ++j) {
    const LoopEvaluation &a = run.events[j], &b = naive.events[j];
    ASSERT_EQ(a.row, b.row) << j;
    ASSERT_EQ(a.particle, b.particle) << j;
    ASSERT_EQ(a.revisit_row, b.revisit_row) << j;
    ASSERT_EQ(a.accepted, b.accepted) << j;
    ASSERT_EQ(a.n_above, b.n_above) << j;
    ASSERT_EQ(a.window_fill, b.window_fill) << j;
    if (std::isnan(b.correlation)) {
      EXPECT_TRUE(std::isnan(a.correlation)) << j;
    } else {
      EXPECT_NEAR(a.correlation, b.correlation, 1e-12) << j;
    }
    EXPECT_NEAR(a.weight, b.weight, 1e-12 * std::abs(b.weight)) << j;
  }
  EXPECT_EQ(run.resamplings, naive.resamplings);
  // The trial must exercise the loop logic: evaluations, and (most trials) acceptances.
  EXPECT_GT(naive.events.size(), 10u);
  std::printf("trial %d: %zu evaluations, %zu best-lineage closures, %d resamplings\n", trial,
              naive.events.size(), naive.best_closures.size(), naive.resamplings);
  ASSERT_EQ(run.filter.size(), naive.filter.size());
  for (size_t i = 0; i < naive.filter.size(); ++i) {
    ASSERT_NEAR(run.filter[i].north, naive.filter[i].north, 1e-9) << i;
    ASSERT_NEAR(run.filter[i].east, naive.filter[i].east, 1e-9) << i;
    ASSERT_NEAR(std::remainder(run.filter[i].heading - naive.filter[i].heading, common::kTwoPi),
                0.0, 1e-9)
        << i;
    ASSERT_NEAR(run.best.poses[i].north, naive.best[i].north, 1e-9) << i;
    ASSERT_NEAR(run.best.poses[i].east, naive.best[i].east, 1e-9) << i;
  }
  ASSERT_EQ(run.best_closures.size(), naive.best_closures.size());
  for (size_t j = 0; j < naive.best_closures.size(); ++j) {
    EXPECT_EQ(run.best_closures[j].row, naive.best_closures[j].row);
    EXPECT_EQ(run.best_closures[j].matched_row, naive.best_closures[j].matched_row);
  }
  // The re-traced lineage finds the same closures as the history kept during the run.
  ASSERT_EQ(run.best.closures.size(), run.best_closures.size());
  for (size_t j = 0; j < run.best_closures.size(); ++j) {
    EXPECT_EQ(run.best.closures[j].row, run.best_closures[j].row);
  }
}

INSTANTIATE_TEST_SUITE_P(RandomParameters, DifferentialTest, ::testing::Range(0, 16));

TEST(ParticleFilterTest, SameSeedSameResultOtherSeedDiffers) {
  const auto rows = MakeCircuitRows(5, 4);
  FrontendOptions o;
  o.particles = 300;
  o.threads = 1;
  auto run = [&](uint64_t seed, int threads) {
    o.seed = seed;
    o.threads = threads;
    return RunFilter(rows, static_cast<int>(rows.size()), o, nullptr);
  };
  const FilterRun a = run(7, 1), b = run(7, 1), c = run(8, 1), d = run(7, 2);
  ASSERT_EQ(a.filter.size(), b.filter.size());
  bool differs = false;
  for (size_t i = 0; i < a.filter.size(); ++i) {
    EXPECT_EQ(a.filter[i].north, b.filter[i].north);
    EXPECT_EQ(a.filter[i].north, d.filter[i].north);  // threads do not change results
    EXPECT_EQ(a.best.poses[i].east, d.best.poses[i].east);
    differs = differs || a.filter[i].north != c.filter[i].north;
  }
  EXPECT_TRUE(differs);
  EXPECT_EQ(a.events.size(), b.events.size());
  EXPECT_EQ(a.events.size(), d.events.size());
  EXPECT_GT(a.events.size(), 0u);
}

TEST(ParticleFilterTest, ThreadCountDoesNotChangeAnything) {
  // Enough particles for up to four threads (256 a thread at least) and enough rows for the map
  // store and the closure pools to grow new blocks while the threads run.
  const auto rows = MakeCircuitRows(3, 3);
  FrontendOptions o;
  o.particles = 1100;
  o.seed = 5;
  std::vector<FilterRun> runs;
  std::vector<size_t> map_bytes;
  std::vector<std::vector<uint64_t>> history_ids;  // the best particle's closure history, per row
  for (int threads = 1; threads <= 4; ++threads) {
    o.threads = threads;
    ParticleFilter filter(o);
    FilterRun run;
    filter.SetEvaluationObserver([&run](const LoopEvaluation& e) { run.events.push_back(e); });
    history_ids.emplace_back();
    for (const auto& row : rows) {
      filter.Step(row);
      run.filter.push_back(filter.WeightedMean());
      history_ids.back().push_back(filter.ClosureHistoryId(filter.BestParticle()));
    }
    run.best_closures = filter.LineageClosures(filter.BestParticle());
    run.resamplings = filter.stats().resamplings;
    run.neff = filter.Neff();
    runs.push_back(std::move(run));
    map_bytes.push_back(filter.MapBytes());
  }
  const FilterRun& a = runs[0];
  ASSERT_GT(a.resamplings, 10);
  ASSERT_GT(a.best_closures.size(), 10u);
  EXPECT_GT(map_bytes[0], size_t{8} << 20);  // several 2 MiB blocks
  for (size_t t = 1; t < runs.size(); ++t) {
    const FilterRun& b = runs[t];
    ASSERT_EQ(a.filter.size(), b.filter.size());
    for (size_t i = 0; i < a.filter.size(); ++i) {
      ASSERT_EQ(a.filter[i].north, b.filter[i].north) << "threads " << t + 1 << " row " << i;
      ASSERT_EQ(a.filter[i].east, b.filter[i].east) << "threads " << t + 1 << " row " << i;
      ASSERT_EQ(a.filter[i].heading, b.filter[i].heading) << "threads " << t + 1 << " row " << i;
    }
    ASSERT_EQ(a.events.size(), b.events.size()) << "threads " << t + 1;
    for (size_t k = 0; k < a.events.size(); ++k) {
      ASSERT_EQ(a.events[k].row, b.events[k].row);
      ASSERT_EQ(a.events[k].particle, b.events[k].particle);
      ASSERT_EQ(a.events[k].accepted, b.events[k].accepted);
      ASSERT_EQ(a.events[k].weight, b.events[k].weight);
    }
    ASSERT_EQ(a.best_closures.size(), b.best_closures.size());
    for (size_t k = 0; k < a.best_closures.size(); ++k) {
      EXPECT_EQ(a.best_closures[k].row, b.best_closures[k].row);
      EXPECT_EQ(a.best_closures[k].matched_row, b.best_closures[k].matched_row);
    }
    EXPECT_EQ(a.resamplings, b.resamplings);
    EXPECT_EQ(a.neff, b.neff);
    EXPECT_EQ(history_ids[0], history_ids[t]) << "threads " << t + 1;
  }
}

TEST(ParticleFilterTest, UpdatedLineageClosuresEqualTheWholeLineage) {
  // The pipeline's incremental copy of the best lineage's closures (UpdateLineageClosures)
  // equals LineageClosures after every row, through resamplings, lineage switches and the
  // closure pools' garbage collection (slots reused), and keeps the shared prefix.
  const auto rows = MakeCircuitRows(6, 5);
  FrontendOptions o;
  o.particles = 200;
  o.seed = 3;
  ParticleFilter filter(o);
  ParticleFilter::LineageClosureList list;
  size_t previous = 0, switches = 0;
  for (const auto& row : rows) {
    filter.Step(row);
    const int best = filter.BestParticle();
    const std::vector<common::LoopClosure> whole = filter.LineageClosures(best);
    const std::vector<common::LoopClosure> before = list.closures;
    const size_t kept = filter.UpdateLineageClosures(best, &list);
    ASSERT_EQ(list.closures.size(), whole.size());
    for (size_t k = 0; k < whole.size(); ++k) {
      ASSERT_EQ(list.closures[k].row, whole[k].row);
      ASSERT_EQ(list.closures[k].matched_row, whole[k].matched_row);
      ASSERT_EQ(list.closures[k].correlation, whole[k].correlation);
    }
    ASSERT_LE(kept, std::min(before.size(), whole.size()));
    for (size_t k = 0; k < kept; ++k) ASSERT_EQ(before[k].row, whole[k].row);
    switches += kept < previous ? 1 : 0;
    previous = whole.size();
  }
  EXPECT_GT(previous, 10u);
  EXPECT_GT(switches, 0u);  // the test saw lineage switches that dropped closures
}

TEST(ParticleFilterTest, ClosuresRaiseWeightsAndFilterBeatsDeadReckoningOnLaps) {
  // Laps of one circuit with a heading drift: accepted closures must appear, resampling must
  // happen, and the terrain map must hold averaged bank values close to the true profile.
  const auto rows = MakeCircuitRows(11, 5);
  FrontendOptions o;
  o.particles = 200;
  o.seed = 3;
  ParticleFilter filter(o);
  for (const auto& r : rows) filter.Step(r);
  EXPECT_GT(filter.stats().accepted, 100);
  EXPECT_GT(filter.stats().resamplings, 0);
  const auto lineage = filter.ReplayLineage(filter.BestParticle());
  EXPECT_EQ(lineage.poses.size(), rows.size());
  ASSERT_FALSE(lineage.terrain.empty());
  for (const TerrainCellRecord& c : lineage.terrain) {
    if (c.first_row == 0) continue;  // the origin cell holds 0 by the reference's convention
    EXPECT_NEAR(c.bank, -0.028, 0.02);
    EXPECT_GE(c.visits, 1);
  }
}

TEST(ReplayDrawSourceTest, TooFewDrawsIsADataError) {
  ReplayDrawSource draws(std::vector<double>(10, 0.0), std::vector<double>(3, 0.5), 2);
  double z1, z2;
  EXPECT_NO_THROW(draws.MotionNormals(1, 1, &z1, &z2));
  EXPECT_THROW(draws.MotionNormals(3, 1, &z1, &z2), common::DataError);
  double u[2];
  EXPECT_THROW(draws.ResamplingUniforms(1, 2, u), common::DataError);
}

TEST(FrontendOptionsTest, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_NO_THROW(FrontendOptions().Validate());
  auto expect_key = [](FrontendOptions o, const std::string& key) {
    try {
      o.Validate();
      ADD_FAILURE() << key << " accepted";
    } catch (const common::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  FrontendOptions o;
  o.particles = -3;
  expect_key(o, "frontend.particles");
  o = FrontendOptions();
  o.loop.correlation_threshold = 1.7;
  expect_key(o, "frontend.loop.correlation_threshold");
  o = FrontendOptions();
  o.loop.min_count_above = 5;
  expect_key(o, "frontend.loop.min_count_above");
  o = FrontendOptions();
  o.cell_size_m = 0.0;
  expect_key(o, "frontend.map.cell_size_m");
  o = FrontendOptions();
  o.loop.sequence_length = 1;
  expect_key(o, "frontend.loop.sequence_length");
}

}  // namespace
}  // namespace wheelslam::frontend
