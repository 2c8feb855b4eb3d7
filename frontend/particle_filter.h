// The Wheel-SLAM Rao-Blackwellized particle filter (Wu et al., RA-L 2022, Algorithm 1), exactly as
// the reference implementation behaves (shared/docs/frontend-reference.md): per particle a
// trajectory sampled from the DR, a grid map of bank angles and a sliding window of roll-sequence
// correlations; accepted loop closures raise the weight; stratified resampling when Neff is low.
//
// Memory follows particles x rows: maps are copy-on-write tries (terrain_map.h), closure histories
// are shared persistent lists, and trajectories are not stored per particle at all: the ancestry
// is kept as one parent array per resampling, and a lineage's poses are re-traced from the
// random-access draws (draw_source.h) when asked for.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "common/dr_types.h"
#include "common/huge_pages.h"
#include "common/loop_closure.h"
#include "common/pose2.h"
#include "frontend/draw_source.h"
#include "frontend/frontend_options.h"
#include "frontend/prior_map.h"
#include "frontend/terrain_map.h"
#include "frontend/worker_pool.h"

namespace wheelslam::frontend {

/// One correlation evaluation of one particle (the --trace record; loop_evaluations.csv).
struct LoopEvaluation {
  int row = 0;
  int particle = 0;
  int revisit_row = 0;      ///< first-visit row k of the revisited cell
  double correlation = 0.0;  ///< Pearson r of the two roll sequences (NaN for zero variance)
  int window_fill = 0;
  int n_above = 0;
  bool accepted = false;
  double weight = 0.0;  ///< after the update, before normalisation
};

/// A cell of a particle's terrain map, for output (terrain_map.csv).
struct TerrainCellRecord {
  int32_t cell_north = 0;
  int32_t cell_east = 0;
  double center_north = 0.0;
  double center_east = 0.0;
  double bank = 0.0;
  int visits = 0;
  int first_row = 0;
};

struct FilterStats {
  int rows = 0;
  long long evaluations = 0;
  long long accepted = 0;
  int resamplings = 0;
  /// Rows whose weights summed to zero or overflowed (the run goes on as the reference would;
  /// the summary warns).
  int degenerate_weight_rows = 0;
  double seconds_particles = 0.0;   ///< motion, mapping, loop detection
  double seconds_resampling = 0.0;
  double seconds_output = 0.0;      ///< normalisation, Neff, weighted mean
};

class ParticleFilter {
 public:
  /// `draws` defaults to a SeededDrawSource(options.seed). Throws common::ConfigError for invalid
  /// options.
  explicit ParticleFilter(const FrontendOptions& options,
                          std::shared_ptr<const DrawSource> draws = nullptr);
  ~ParticleFilter();
  ParticleFilter(const ParticleFilter&) = delete;
  ParticleFilter& operator=(const ParticleFilter&) = delete;

  /// Starts every particle with the cells of earlier drives (localization in a prior map), before
  /// the first Step. The motion draws follow the drive's own rows, so a drive that never meets
  /// the map is the plain run's, bit for bit; a start drawn about options().start is drawn on the
  /// map's rows where it meets them (StartPose). The map's rows come first in the filter's row numbering: rows
  /// 0..first_row()-1 are the map's (each drive's in turn), and the drive's own row 0 is
  /// first_row(); closures against the map match rows below first_row(). The cells are made as
  /// a particle driving the map's poses would have made them (the first row in a cell creates it,
  /// with that row's heading); the correlation test reads the map's rolls as it reads its own,
  /// and a map cell is always old enough to be revisited (its drive is over). Throws
  /// std::logic_error after the first row, std::invalid_argument for a drive whose rolls and
  /// poses differ in length, std::out_of_range for a pose beyond the map's range of cells.
  void SetPriorMap(const PriorMap& map);
  /// The drive's own row 0 in the filter's row numbering (0 without a prior map).
  int first_row() const { return first_row_; }

  /// Processes the next DR row (row 0 first: it initialises and carries no motion).
  void Step(const common::DrRow& row);
  /// Room for `rows` rows in the per-row histories (optional: saves their regrowth).
  void Reserve(int rows);

  /// Called for every correlation evaluation when set (costs nothing when unset).
  void SetEvaluationObserver(std::function<void(const LoopEvaluation&)> observer);

  int rows() const { return rows_; }
  int particles() const { return static_cast<int>(particles_.size()); }
  /// The filter output of the last row: the weighted mean with the reference's heading rule.
  const common::Pose2& WeightedMean() const { return mean_; }
  /// Neff = 1 / sum(wn^2) of the last row, before resampling.
  double Neff() const { return neff_; }
  /// The first particle with the largest weight.
  int BestParticle() const;
  const common::Pose2& Pose(int particle) const { return poses_[particle]; }
  double Weight(int particle) const { return weights_[particle]; }
  int ClosureCount(int particle) const { return particles_[particle].closures; }

  /// The accepted closures in the history of `particle` (its lineage), ordered by row.
  std::vector<common::LoopClosure> LineageClosures(int particle) const;
  /// Identifies a particle's closure history: equal ids, equal histories (0 = none yet).
  uint64_t ClosureHistoryId(int particle) const;
  /// A lineage's closures as a caller keeps them between rows (UpdateLineageClosures).
  struct LineageClosureList {
    std::vector<common::LoopClosure> closures;  ///< ordered by row
    std::vector<uint64_t> ids;                  ///< the history id of each closure's node
  };
  /// Makes `list` the closures of `particle`'s lineage (equal to LineageClosures(particle)),
  /// reading only the closures after the newest one it shares with the list's previous
  /// content: a closure's node is named by (row, accepting particle) for good and its
  /// ancestry never changes, so the walk from the head stops at the first node the list holds.
  /// Returns how many closures of the previous content were kept (the common prefix). Cost: the
  /// changed suffix (times log n), not the lineage.
  size_t UpdateLineageClosures(int particle, LineageClosureList* list) const;
  /// The lineage of `particle` re-traced from row 0 with the same draws and arithmetic: its poses
  /// (the drive's rows: first_row()..rows()-1), its terrain map with averaged bank values (the
  /// prior map's cells included), and its closures.
  struct Lineage {
    std::vector<common::Pose2> poses;
    std::vector<TerrainCellRecord> terrain;
    std::vector<common::LoopClosure> closures;
  };
  Lineage ReplayLineage(int particle) const;

  const FilterStats& stats() const { return stats_; }
  /// Memory held by all particles' terrain maps (the store's node chunks) [bytes].
  size_t MapBytes() const { return maps_.bytes_reserved(); }
  const FrontendOptions& options() const { return options_; }

 private:
  /// What one particle's step reads and writes besides its map (the lineage replay has one too).
  struct Core {
    common::Pose2 pose;
    int32_t prev_cell_north = 0;
    int32_t prev_cell_east = 0;
    int last_revisit_row = -2;  ///< "none": compares < i - 1 for every row i >= 1
    int window_fill = 0;
    int window_head = 0;
    int window_slot = 0;  ///< the current row's slot
  };
  struct Particle {
    Core core;
    int closures = 0;
    TerrainMap map;
    uint32_t history = 0;  ///< newest closure node of the lineage (0: none)
  };
  /// Accepted closures of all lineages: a forest of persistent lists (each node points to the
  /// previous closure of its lineage), shared by resampled copies, reclaimed by mark and sweep.
  /// Each thread of the particle loop pushes to its own pool: an index is
  /// (pool << kClosurePoolShift) | slot.
  struct ClosureNode {
    common::LoopClosure closure;
    uint32_t parent = 0;   ///< 0: none
    int32_t particle = 0;  ///< that accepted it (with closure.row: the history's id)
  };
  struct alignas(64) ClosurePool {  // a cache line apart: each thread writes its own
    common::BlockArray<ClosureNode> nodes;  ///< slot 0 unused
    common::BlockArray<uint32_t> mark;
    std::vector<uint32_t> free;
    size_t pushed_since_gc = 0;
    ClosurePool() {
      nodes.Grow();
      mark.Grow();
    }
  };
  static constexpr int kClosurePoolShift = 28;
  static constexpr uint32_t kClosureSlotMask = (1u << kClosurePoolShift) - 1;
  uint32_t PushClosure(int pool, uint32_t parent, const common::LoopClosure& closure, int particle);
  ClosureNode& ClosureAt(uint32_t index) const;
  void CollectClosureGarbage();
  /// The outcome of a step that evaluated a correlation.
  struct Evaluation {
    bool evaluated = false;
    bool accepted = false;
    int matched_row = 0;
    double correlation = 0.0;
    int n_above = 0;
    double rms = 0.0;  ///< of the window values above the threshold
  };

  void Initialize();
  /// A particle's start pose (StartOptions): the start itself; or drawn about it; or, where the
  /// start's region (3 sigma) meets the prior map, drawn on the map's rows in it by the start's
  /// density (a vehicle starts on a road, and the map says where those are).
  common::Pose2 StartPose(int particle) const;
  /// The map rows a start may be drawn on (StartPose), with their cumulative density.
  void FindStartCandidates();
  /// The map's cells into `map` (SetPriorMap; the lineage replay renders them again).
  template <class Map>
  void RenderPriorMap(Map* map) const;
  /// The cell beside (cn, ce) (3 x 3) of the earliest pass heading the same way before `row`,
  /// or nullptr.
  template <class Map>
  const TerrainCell* EarliestPassBeside(int32_t cn, int32_t ce, int row, double heading,
                                        const Map& map) const;
  /// The start cell of a particle's map (the reference's origin cell) unless the map has it.
  template <class Map>
  void AddStartCell(const common::Pose2& start, Core* core, Map* map) const;
  /// Whether a full roll sequence ends at `row` within its drive (the matched row of a revisit).
  bool HasSequence(int row) const;
  void UpdateParticles(const common::DrRow& row);
  // frontend-reference.md steps 1-3 and 5 for one particle at row i, on any map type; true when
  // step 4 (entering a cell) follows.
  template <class Map>
  bool MoveAndAdvance(int i, const common::DrRow& row, double z1, double z2, Core* core,
                      double* window, Map* map) const;
  // Step 4.
  template <class Map>
  Evaluation EnterCell(int i, const common::DrRow& row, Core* core, double* window,
                       Map* map) const;
  /// The weight update and closure history of an evaluation; `thread` picks the closure pool and
  /// the counters (the threads of the particle loop each apply their own particles').
  void ApplyEvaluation(int index, const Evaluation& e, int thread);
  /// Pearson r of the roll sequences ending at the two rows; `cache` is the caller's thread.
  double Correlation(int row, int matched_row, int cache = 0) const;
  void CenterCurrentSequence(int row) const;
  void PrepareWindowStatistics(int row);
  /// `sum`: the sum of the weights of this row, before normalisation.
  void Resample(double sum);
  void ComputeOutput();

  FrontendOptions options_;
  std::shared_ptr<const DrawSource> draws_;
  std::function<void(const LoopEvaluation&)> observer_;

  TerrainMapStore maps_;
  std::vector<Particle> particles_;
  // Weights and poses again, densely: the per-row sums on the calling thread read these alone
  // (reading the particles would pull every cache line the other threads write).
  std::vector<double> weights_;
  std::vector<common::Pose2> poses_;
  std::vector<double> windows_;  ///< W slots per particle, a ring buffer each
  int rows_ = 0;
  int first_row_ = 0;                ///< the drive's row 0 (after the prior map's rows)
  std::vector<int> segment_starts_;  ///< first row of each prior drive, then first_row_
  PriorMap prior_;                   ///< kept for the lineage replay
  TerrainMap prior_map_;             ///< the prior map's cells, shared by every particle's map
  std::vector<common::Pose2> start_candidates_;  ///< FindStartCandidates
  std::vector<double> start_cumulative_;
  std::vector<common::Pose2> start_poses_;  ///< each particle's, at the drive's row 0
  common::Pose2 mean_;
  double neff_ = 0.0;
  mutable std::vector<ClosurePool> closure_pools_;  ///< one per thread (kept in place: never resized)
  size_t closures_live_after_gc_ = 0;
  uint32_t closure_gc_epoch_ = 0;

  std::vector<common::DrRow> inputs_;  ///< the rows seen so far (motion inputs, for re-tracing)
  std::vector<double> times_;          ///< their times (what the cells' visit rows refer to)
  // Roll history and per-row statistics of the L-sample sequence ending at each row.
  std::vector<double> rolls_;
  std::vector<double> sequence_mean_;
  std::vector<double> sequence_norm_;  ///< sqrt(sum of squared deviations)
  mutable std::vector<double> current_centered_;
  mutable int current_centered_row_ = -1;
  /// What each thread of the particle loop writes, a cache line apart from the others' (vector
  /// headers side by side would be written by both cores at every push_back).
  struct alignas(64) ThreadScratch {
    std::vector<int> pending;             ///< particles entering a cell this row
    std::vector<LoopEvaluation> trace;    ///< for the observer, in particle order
    long long evaluated = 0;              ///< counters of this row
    long long accepted = 0;
    // Correlations by matched row, valid for the row they were computed at.
    std::vector<double> correlation_cache;
    std::vector<int> correlation_cache_row;
  };
  mutable std::vector<ThreadScratch> scratch_;

  // Ancestry: parents of each resampling and the row it happened after.
  std::vector<int> resampling_rows_;
  std::vector<std::vector<int32_t>> resampling_parents_;

  std::unique_ptr<WorkerPool> workers_;
  std::vector<double> row_normals_;
  std::vector<double> scratch_u_;
  std::vector<double> scratch_cumulative_;
  // Resampling's next generation, kept between resamplings (fresh buffers would be faulted in).
  std::vector<Particle> next_particles_;
  std::vector<double> next_windows_;
  std::vector<double> next_weights_;
  std::vector<common::Pose2> next_poses_;
  FilterStats stats_;
};

}  // namespace wheelslam::frontend
