#include "frontend/particle_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "common/angles.h"
#include "common/portable_math.h"
#include "common/random.h"

namespace wheelslam::frontend {

using common::DrRow;
using common::Pose2;
using common::WrapOnce;

namespace {

using Clock = std::chrono::steady_clock;

// Below this many particles per thread the fork-join overhead (a few microseconds a row)
// outweighs the parallel work.
constexpr int kMinParticlesPerThread = 256;
// Below this many particles every map stays in the caches (prefetching them costs ~3 % then).
constexpr int kMinParticlesToPrefetch = 1000;
// A prior map's later pass makes a cell of the earliest pass the same way that has one within
// this many cells each way (RenderPriorMap): the 3 x 3 cells about it, 1.5 m aside at 1.5 m
// cells, the spread of a car's line within its lane; ...
constexpr int32_t kMapCorridorCells = 1;
// ... an earlier pass is one at least this many rows before (a pass's own cells lie behind it).
constexpr int kSamePassRows = 20;
// The stream of the start poses' draws (StartOptions), apart from the motion and resampling draws.
constexpr uint64_t kStartPoseStream = 0x5354415254ULL;
// A start drawn on the prior map (ParticleFilter::StartPose): the map rows within this many
// sigmas of the start (Mahalanobis distance over north, east and heading) are candidates ...
constexpr double kStartOnMapSigmas = 3.0;
// ... each particle takes one, weighted by the start's density, and moves off it by a normal
// of these stds, so that no two particles start alike: a quarter of the 0.5 m row spacing, and a
// heading spread well inside the gate of 30 deg. The stds below which a coordinate of the start
// counts as this well known (a std of 0 would admit no map row).
constexpr double kStartOnMapPositionStdM = 0.125;
constexpr double kStartOnMapHeadingStdRad = common::DegToRad(0.25);

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// The motion model of frontend-reference.md: the midpoint heading uses the nominal increment.
inline void MoveParticle(const DrRow& row, double z1, double z2, const MotionOptions& motion,
                         Pose2* pose) {
  const double phi = WrapOnce(pose->heading + row.heading_increment / 2.0);
  const double distance = row.distance + motion.distance_std_ratio * row.distance * z1;
  const double heading_increment = row.heading_increment + motion.heading_increment_std * z2;
  double sin_phi, cos_phi;
  common::PortableSinCos(phi, &sin_phi, &cos_phi);
  pose->north += distance * cos_phi;
  pose->east += distance * sin_phi;
  pose->heading = WrapOnce(pose->heading + heading_increment);
}

/// k(v) = ceil(v/g - 0.5) for v >= 0, else -ceil(|v|/g - 0.5).
inline int32_t CellIndex(double v, double cell_size) {
  const double k = v >= 0.0 ? std::ceil(v / cell_size - 0.5) : -std::ceil(-v / cell_size - 0.5);
  if (!(std::abs(k) < 1e9)) throw std::out_of_range("particle position out of the map's range");
  return static_cast<int32_t>(k);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Closure histories.

ParticleFilter::ClosureNode& ParticleFilter::ClosureAt(uint32_t index) const {
  return closure_pools_[index >> kClosurePoolShift].nodes[index & kClosureSlotMask];
}

uint32_t ParticleFilter::PushClosure(int pool_index, uint32_t parent,
                                     const common::LoopClosure& closure, int particle) {
  ClosurePool& pool = closure_pools_[pool_index];
  uint32_t slot;
  if (!pool.free.empty()) {
    slot = pool.free.back();
    pool.free.pop_back();
  } else {
    if (pool.nodes.size() >= (size_t{1} << kClosurePoolShift)) {
      throw std::length_error("closure histories: a pool is full (2^28 closures alive)");
    }
    pool.mark.Grow();  // first: if the nodes cannot grow, the extra mark is harmless
    slot = static_cast<uint32_t>(pool.nodes.Grow());
  }
  pool.nodes[slot] = {closure, parent, particle};
  pool.mark[slot] = 0;
  ++pool.pushed_since_gc;
  return (static_cast<uint32_t>(pool_index) << kClosurePoolShift) | slot;
}

void ParticleFilter::CollectClosureGarbage() {
  // Marking costs the live nodes, sweeping the pools: collect when the garbage outgrows both.
  size_t pushed = 0, pooled = 0;
  for (const ClosurePool& pool : closure_pools_) {
    pushed += pool.pushed_since_gc;
    pooled += pool.nodes.size();
  }
  if (pushed <= std::max({3 * closures_live_after_gc_, pooled / 4, size_t{4096}})) return;
  if (++closure_gc_epoch_ == 0) closure_gc_epoch_ = 1;
  size_t live = 0;
  for (const Particle& p : particles_) {
    for (uint32_t node = p.history; node != 0;) {
      uint32_t& mark = closure_pools_[node >> kClosurePoolShift].mark[node & kClosureSlotMask];
      if (mark == closure_gc_epoch_) break;
      mark = closure_gc_epoch_;
      ++live;
      node = ClosureAt(node).parent;
    }
  }
  for (ClosurePool& pool : closure_pools_) {
    pool.free.clear();
    // From the highest slot down, so that the lowest come out first.
    for (uint32_t slot = static_cast<uint32_t>(pool.nodes.size()) - 1; slot >= 1; --slot) {
      if (pool.mark[slot] != closure_gc_epoch_) pool.free.push_back(slot);
    }
    pool.pushed_since_gc = 0;
  }
  closures_live_after_gc_ = live;
}

// ---------------------------------------------------------------------------------------------

ParticleFilter::ParticleFilter(const FrontendOptions& options,
                               std::shared_ptr<const DrawSource> draws)
    : options_(options), draws_(std::move(draws)) {
  options_.Validate();
  if (!draws_) draws_ = std::make_shared<SeededDrawSource>(options_.seed);
  particles_.resize(options_.particles);
  weights_.assign(options_.particles, 1.0 / options_.particles);
  poses_.assign(options_.particles, {0.0, 0.0, options_.initial_heading});
  windows_.assign(static_cast<size_t>(options_.particles) * options_.loop.window, -1.0);
  scratch_u_.resize(options_.particles);
  scratch_cumulative_.resize(options_.particles);
  int threads = options_.threads;
  if (threads == 0) threads = std::min(4, std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
  threads = std::max(1, std::min(threads, options_.particles / kMinParticlesPerThread));
  if (threads > 1) workers_ = std::make_unique<WorkerPool>(threads);
  maps_.SetArenas(threads);
  scratch_.resize(threads);
  closure_pools_.resize(threads);
}

ParticleFilter::~ParticleFilter() = default;

void ParticleFilter::Reserve(int rows) {
  const size_t n = static_cast<size_t>(std::max(rows, 0));
  inputs_.reserve(n);
  times_.reserve(n);
  rolls_.reserve(n);
  sequence_mean_.reserve(n);
  sequence_norm_.reserve(n);
  for (ThreadScratch& s : scratch_) {
    s.correlation_cache.reserve(n);
    s.correlation_cache_row.reserve(n);
  }
}

void ParticleFilter::SetEvaluationObserver(std::function<void(const LoopEvaluation&)> observer) {
  observer_ = std::move(observer);
}

Pose2 ParticleFilter::StartPose(int particle) const {
  const StartOptions& s = options_.start;
  Pose2 pose{s.north_m, s.east_m, options_.initial_heading};
  if (!s.drawn()) return pose;
  common::Rng rng(common::HashCombine(options_.seed, kStartPoseStream,
                                      static_cast<uint64_t>(particle)));
  if (!start_candidates_.empty()) {
    // A map row by the start's density (inverse of the cumulative weights), then moved off it.
    const double u = rng.Uniform() * start_cumulative_.back();
    const size_t j = static_cast<size_t>(
        std::upper_bound(start_cumulative_.begin(), start_cumulative_.end(), u) -
        start_cumulative_.begin());
    const Pose2& on_map = start_candidates_[std::min(j, start_candidates_.size() - 1)];
    return {on_map.north + kStartOnMapPositionStdM * rng.Normal(),
            on_map.east + kStartOnMapPositionStdM * rng.Normal(),
            common::WrapAngle(on_map.heading + kStartOnMapHeadingStdRad * rng.Normal())};
  }
  pose.north += s.north_std_m * rng.Normal();
  pose.east += s.east_std_m * rng.Normal();
  pose.heading = common::WrapAngle(pose.heading + s.heading_std * rng.Normal());
  return pose;
}

void ParticleFilter::FindStartCandidates() {
  const StartOptions& s = options_.start;
  if (!s.drawn()) return;
  const double sn = std::max(s.north_std_m, kStartOnMapPositionStdM);
  const double se = std::max(s.east_std_m, kStartOnMapPositionStdM);
  const double sh = std::max(s.heading_std, kStartOnMapHeadingStdRad);
  const double limit = kStartOnMapSigmas * kStartOnMapSigmas;
  double cumulative = 0.0;
  for (const PriorDrive& drive : prior_.drives) {
    for (const Pose2& pose : drive.poses) {
      const double dn = (pose.north - s.north_m) / sn;
      const double de = (pose.east - s.east_m) / se;
      const double dh = common::WrapAngle(pose.heading - options_.initial_heading) / sh;
      const double d2 = dn * dn + de * de + dh * dh;
      if (!(d2 <= limit)) continue;
      cumulative += std::exp(-0.5 * d2);
      start_candidates_.push_back(pose);
      start_cumulative_.push_back(cumulative);
    }
  }
}

bool ParticleFilter::HasSequence(int row) const {
  // The drive the row belongs to: the last segment starting at or before it.
  const auto next = std::upper_bound(segment_starts_.begin(), segment_starts_.end(), row);
  const int start = next == segment_starts_.begin() ? 0 : *(next - 1);
  return row >= start + options_.loop.sequence_length - 1;
}

void ParticleFilter::PrepareWindowStatistics(int row) {
  const int L = options_.loop.sequence_length;
  // A sequence lies within one drive (a prior map's, or this one).
  const int segment_start = segment_starts_.empty() ? 0 : segment_starts_.back();
  sequence_mean_.push_back(0.0);
  sequence_norm_.push_back(0.0);
  for (ThreadScratch& s : scratch_) {
    s.correlation_cache.push_back(0.0);
    s.correlation_cache_row.push_back(-1);
  }
  if (row < segment_start + L - 1) return;
  const double* x = rolls_.data() + (row - L + 1);
  double sum = 0.0;
  for (int j = 0; j < L; ++j) sum += x[j];
  const double mean = sum / L;
  double ss = 0.0;
  for (int j = 0; j < L; ++j) ss += (x[j] - mean) * (x[j] - mean);
  sequence_mean_[row] = mean;
  sequence_norm_[row] = std::sqrt(ss);
}

// Pearson correlation of roll[row-L+1 .. row] and roll[matched-L+1 .. matched]. All particles at
// one row share the current sequence, and many revisit the same matched row: cache per row.
void ParticleFilter::CenterCurrentSequence(int row) const {
  if (current_centered_row_ == row) return;
  const int L = options_.loop.sequence_length;
  current_centered_.resize(L);
  const double* x = rolls_.data() + (row - L + 1);
  for (int j = 0; j < L; ++j) current_centered_[j] = x[j] - sequence_mean_[row];
  current_centered_row_ = row;
}

double ParticleFilter::Correlation(int row, int matched_row, int cache) const {
  ThreadScratch& scratch = scratch_[cache];
  std::vector<int>& cache_row = scratch.correlation_cache_row;
  if (cache_row[matched_row] == row) return scratch.correlation_cache[matched_row];
  const int L = options_.loop.sequence_length;
  CenterCurrentSequence(row);  // done before the threads start for the filter's own row
  double r = std::numeric_limits<double>::quiet_NaN();
  const double denominator = sequence_norm_[row] * sequence_norm_[matched_row];
  if (denominator > 0.0) {
    const double* xc = current_centered_.data();
    const double* y = rolls_.data() + (matched_row - L + 1);
    const double my = sequence_mean_[matched_row];
    double acc[4] = {0.0, 0.0, 0.0, 0.0};
    int j = 0;
    for (; j + 4 <= L; j += 4) {
      acc[0] += xc[j] * (y[j] - my);
      acc[1] += xc[j + 1] * (y[j + 1] - my);
      acc[2] += xc[j + 2] * (y[j + 2] - my);
      acc[3] += xc[j + 3] * (y[j + 3] - my);
    }
    for (; j < L; ++j) acc[0] += xc[j] * (y[j] - my);
    r = ((acc[0] + acc[1]) + (acc[2] + acc[3])) / denominator;
  }
  cache_row[matched_row] = row;
  scratch.correlation_cache[matched_row] = r;
  return r;
}

namespace {

/// The filter's map: decisions only (the averaged bank value is re-traced for output).
struct DecisionMap {
  TerrainMapStore* store;
  TerrainMap* map;
  int thread = 0;  ///< arena and correlation cache
  const TerrainCell* Find(int32_t cn, int32_t ce) const { return store->Find(map, cn, ce); }
  TerrainCell& Mutable(int32_t cn, int32_t ce) { return store->Mutable(map, cn, ce, thread); }
  void Average(int32_t, int32_t, double) {}
  void CountVisit(int32_t, int32_t) {}
};

/// The lineage replay's map: one particle, every field, including the averaged bank value.
struct FullMap {
  static constexpr int thread = 0;
  struct Cell {
    TerrainCell decision;
    double value = 0.0;
    int count = 0;
  };
  std::unordered_map<uint64_t, Cell> cells;
  static uint64_t Key(int32_t cn, int32_t ce) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(cn)) << 32) | static_cast<uint32_t>(ce);
  }
  const TerrainCell* Find(int32_t cn, int32_t ce) const {
    auto it = cells.find(Key(cn, ce));
    return it == cells.end() ? nullptr : &it->second.decision;
  }
  TerrainCell& Mutable(int32_t cn, int32_t ce) { return cells[Key(cn, ce)].decision; }
  // value = value * n/(n+1) + roll/(n+1); n += 1 (the reference's running mean).
  void Average(int32_t cn, int32_t ce, double roll) {
    Cell& c = cells[Key(cn, ce)];
    const double n = c.count;
    c.value = c.value * n / (n + 1.0) + roll / (n + 1.0);
    ++c.count;
  }
  void CountVisit(int32_t cn, int32_t ce) { ++cells[Key(cn, ce)].count; }
};

}  // namespace

template <class Map>
const TerrainCell* ParticleFilter::EarliestPassBeside(int32_t cn, int32_t ce, int row,
                                                     double heading, const Map& map) const {
  const TerrainCell* earliest = nullptr;
  for (int32_t dn = -kMapCorridorCells; dn <= kMapCorridorCells; ++dn) {
    for (int32_t de = -kMapCorridorCells; de <= kMapCorridorCells; ++de) {
      const TerrainCell* c = map.Find(cn + dn, ce + de);
      if (c != nullptr && c->first_row < row - kSamePassRows &&
          std::abs(WrapOnce(heading - c->entry_heading)) <= options_.loop.max_heading_difference &&
          (earliest == nullptr || c->first_row < earliest->first_row)) {
        earliest = c;
      }
    }
  }
  return earliest;
}

template <class Map>
void ParticleFilter::RenderPriorMap(Map* map) const {
  const double g = options_.cell_size_m;
  for (size_t d = 0; d < prior_.drives.size(); ++d) {
    const PriorDrive& drive = prior_.drives[d];
    int32_t prev_north = 0, prev_east = 0;
    for (size_t j = 0; j < drive.rolls.size(); ++j) {
      const Pose2& pose = drive.poses[j];
      const int32_t cn = CellIndex(pose.north, g);
      const int32_t ce = CellIndex(pose.east, g);
      const bool same_cell = j > 0 && cn == prev_north && ce == prev_east;
      prev_north = cn;
      prev_east = ce;
      if (same_cell) {
        map->Average(cn, ce, drive.rolls[j]);
        continue;
      }
      if (map->Find(cn, ce) != nullptr) continue;  // entered again: an earlier pass made it
      const int row = segment_starts_[d + (prior_.leading_rows > 0 ? 1 : 0)] + static_cast<int>(j);
      // Beside a cell of an earlier pass the same way, the cell is that pass's place: its row and
      // heading (copied before the map is written).
      TerrainCell made{pose.heading, row, 0};
      if (const TerrainCell* beside = EarliestPassBeside(cn, ce, row, pose.heading, *map)) {
        made = *beside;
      }
      TerrainCell& cell = map->Mutable(cn, ce);
      cell.first_row = made.first_row;
      cell.entry_heading = made.entry_heading;
      cell.SetLastVisitRow(made.first_row);
      map->Average(cn, ce, drive.rolls[j]);
    }
  }
}

template <class Map>
void ParticleFilter::AddStartCell(const Pose2& start, Core* core, Map* map) const {
  // The start cell exists from the start (with bank 0, not the first roll), unless the prior map
  // made it.
  const int32_t cn = CellIndex(start.north, options_.cell_size_m);
  const int32_t ce = CellIndex(start.east, options_.cell_size_m);
  core->prev_cell_north = cn;
  core->prev_cell_east = ce;
  if (map->Find(cn, ce) != nullptr) return;
  TerrainCell& cell = map->Mutable(cn, ce);
  cell.first_row = first_row_;
  cell.entry_heading = start.heading;
  cell.SetLastVisitRow(first_row_);
  map->CountVisit(cn, ce);
}

void ParticleFilter::Initialize() {
  start_poses_.resize(particles());
  for (int k = 0; k < particles(); ++k) {  // weights_ start as the constructor set them
    Particle& p = particles_[k];
    start_poses_[k] = StartPose(k);
    p.core.pose = start_poses_[k];
    poses_[k] = p.core.pose;
    p.map = first_row_ > 0 ? maps_.Share(&prior_map_) : maps_.NewMap();
    DecisionMap map{&maps_, &p.map, 0};
    AddStartCell(p.core.pose, &p.core, &map);
  }
  if (options_.start.drawn()) {
    ComputeOutput();
  } else {
    mean_ = start_poses_[0];
  }
  neff_ = options_.particles;
}

void ParticleFilter::SetPriorMap(const PriorMap& map) {
  if (rows_ > 0) throw std::logic_error("ParticleFilter::SetPriorMap after the first row");
  for (size_t d = 0; d < map.drives.size(); ++d) {
    if (map.drives[d].rolls.size() != map.drives[d].poses.size()) {
      throw std::invalid_argument("ParticleFilter::SetPriorMap: drive " + std::to_string(d) +
                                  " has " + std::to_string(map.drives[d].rolls.size()) +
                                  " rolls and " + std::to_string(map.drives[d].poses.size()) +
                                  " poses");
    }
  }
  if (map.leading_rows < 0) {
    throw std::invalid_argument("ParticleFilter::SetPriorMap: leading rows < 0");
  }
  prior_ = map;
  // The map's rows come first; their times never hold a revisit back.
  const double long_ago = -std::numeric_limits<double>::infinity();
  const auto push_row = [&](double roll) {
    inputs_.push_back({long_ago, 0.0, 0.0, roll});
    times_.push_back(long_ago);
    rolls_.push_back(roll);
    PrepareWindowStatistics(rows_);
    ++rows_;
  };
  if (prior_.leading_rows > 0) {
    segment_starts_.push_back(0);
    for (int j = 0; j < prior_.leading_rows; ++j) push_row(0.0);
  }
  for (const PriorDrive& drive : prior_.drives) {
    segment_starts_.push_back(rows_);
    for (const double roll : drive.rolls) push_row(roll);
  }
  first_row_ = rows_;
  segment_starts_.push_back(first_row_);
  prior_map_ = maps_.NewMap();
  DecisionMap cells{&maps_, &prior_map_, 0};
  RenderPriorMap(&cells);
  FindStartCandidates();
}

template <class Map>
bool ParticleFilter::MoveAndAdvance(int i, const DrRow& row, double z1, double z2, Core* p,
                                    double* window, Map* map) const {
  const int W = options_.loop.window;
  // 1. Motion model and current cell.
  MoveParticle(row, z1, z2, options_.motion, &p->pose);
  const int32_t cn = CellIndex(p->pose.north, options_.cell_size_m);
  const int32_t ce = CellIndex(p->pose.east, options_.cell_size_m);

  // 2. Advance the sliding correlation window; the newest slot holds "no value".
  if (p->window_fill < W) {
    ++p->window_fill;
  } else {
    p->window_head = p->window_head + 1 == W ? 0 : p->window_head + 1;
  }
  p->window_slot = p->window_head + p->window_fill - 1;
  if (p->window_slot >= W) p->window_slot -= W;
  window[p->window_slot] = -1.0;

  // 3. Still in the same cell: average the roll into it (step 5 comes here too: the previous
  // cell is not read again this row).
  const bool same_cell = cn == p->prev_cell_north && ce == p->prev_cell_east;
  p->prev_cell_north = cn;
  p->prev_cell_east = ce;
  if (same_cell && p->last_revisit_row < i - 1) {
    map->Average(cn, ce, row.roll);
    return false;
  }
  return true;
}

template <class Map>
ParticleFilter::Evaluation ParticleFilter::EnterCell(int i, const DrRow& row, Core* p,
                                                     double* window, Map* map) const {
  // 4. Entering a cell (or staying right after a revisit evaluation).
  const LoopOptions& loop = options_.loop;
  const int W = loop.window;
  const int32_t cn = p->prev_cell_north, ce = p->prev_cell_east;
  Evaluation result;
  const TerrainCell* found = map->Find(cn, ce);
  if (found == nullptr) {
    TerrainCell& cell = map->Mutable(cn, ce);
    cell.first_row = i;
    cell.entry_heading = p->pose.heading;
    cell.SetLastVisitRow(i);
    map->Average(cn, ce, row.roll);  // value = roll, count = 1
    return result;
  }
  if (!(row.time - times_[found->last_visit_row()] > loop.revisit_min_interval_s)) return result;
  if (std::abs(WrapOnce(p->pose.heading - found->entry_heading)) > loop.max_heading_difference) {
    return result;
  }
  map->CountVisit(cn, ce);
  const int k = found->first_row;
  // (With a prior map: the matched row's sequence lies within its own drive. The drive's own
  // first rows, without a full sequence yet, are evaluated as the reference evaluates them: a NaN
  // correlation, never accepted; docs/experiments/prior-map.md says why they stay.)
  if (k < loop.sequence_length - 1 || (first_row_ > 0 && !HasSequence(k))) return result;
  p->last_revisit_row = i;
  const double r = Correlation(i, k, map->thread);
  window[p->window_slot] = r;
  int n_above = 0;
  double sum_sq = 0.0;
  for (int s = 0; s < W; ++s) {
    if (window[s] > loop.correlation_threshold) {
      ++n_above;
      sum_sq += window[s] * window[s];
    }
  }
  result.evaluated = true;
  result.matched_row = k;
  result.correlation = r;
  result.n_above = n_above;
  result.accepted =
      p->window_fill == W && n_above > loop.min_count_above && r > loop.correlation_threshold;
  if (result.accepted) {
    result.rms = std::sqrt(sum_sq / n_above);
    map->Mutable(cn, ce).SetLastVisitRow(i);
  }
  return result;
}

void ParticleFilter::ApplyEvaluation(int index, const Evaluation& e, int thread) {
  Particle& p = particles_[index];
  double& weight = weights_[index];
  ThreadScratch& scratch = scratch_[thread];
  const int i = rows_;
  if (e.accepted) {
    const int W = options_.loop.window;
    if (options_.weight_update == WeightUpdate::kReference) {
      weight *= std::exp(e.rms * e.n_above / W);
    } else {
      weight *= (static_cast<double>(e.n_above) / W) * std::exp(e.rms);
    }
    ++p.closures;
    p.history = PushClosure(thread, p.history, {i, e.matched_row, e.correlation, e.n_above}, index);
    ++scratch.accepted;
  }
  ++scratch.evaluated;
  if (observer_) {
    scratch.trace.push_back({i, index, e.matched_row, e.correlation, p.core.window_fill,
                             e.n_above, e.accepted, weight});
  }
}

// Each thread takes a contiguous range of particles in two passes: motion first (prefetching the
// map cells each particle is about to read), then the map work with the weight updates. Nothing
// depends on the threads: each particle's result is its own, the counters are sums, and the
// trace is handed to the observer afterwards in particle order.
void ParticleFilter::UpdateParticles(const DrRow& row) {
  const int i = rows_;
  const int n = particles();
  const int W = options_.loop.window;
  const int threads = static_cast<int>(scratch_.size());
  row_normals_.resize(2 * static_cast<size_t>(n));
  if (i >= options_.loop.sequence_length - 1) CenterCurrentSequence(i);
  // Prefetching pays once the maps outgrow the caches; below that it is only instructions.
  const bool prefetch = n >= kMinParticlesToPrefetch;
  auto task = [&](int t) {
    const int begin = static_cast<int>(static_cast<int64_t>(n) * t / threads);
    const int end = static_cast<int>(static_cast<int64_t>(n) * (t + 1) / threads);
    draws_->RowNormals(i - first_row_, begin, end, row_normals_.data());
    std::vector<int>& pending = scratch_[t].pending;
    pending.clear();
    scratch_[t].trace.clear();
    scratch_[t].evaluated = 0;
    scratch_[t].accepted = 0;
    for (int index = begin; index < end; ++index) {
      Particle& p = particles_[index];
      DecisionMap map{&maps_, &p.map, t};
      const bool enters =
          MoveAndAdvance(i, row, row_normals_[2 * index], row_normals_[2 * index + 1], &p.core,
                         windows_.data() + static_cast<size_t>(index) * W, &map);
      poses_[index] = p.core.pose;
      if (enters) {
        if (prefetch) maps_.Prefetch(p.map, p.core.prev_cell_north, p.core.prev_cell_east);
        pending.push_back(index);
      }
    }
    for (const int index : pending) {
      Particle& p = particles_[index];
      DecisionMap map{&maps_, &p.map, t};
      const Evaluation e =
          EnterCell(i, row, &p.core, windows_.data() + static_cast<size_t>(index) * W, &map);
      if (e.evaluated) ApplyEvaluation(index, e, t);
    }
  };
  if (workers_) {
    workers_->Run(task);
  } else {
    task(0);
  }
  for (const ThreadScratch& s : scratch_) {  // threads hold ascending ranges of particles
    stats_.evaluations += s.evaluated;
    stats_.accepted += s.accepted;
    if (observer_) {
      for (const LoopEvaluation& e : s.trace) observer_(e);
    }
  }
}

void ParticleFilter::Step(const DrRow& row) {
  const int i = rows_;
  inputs_.push_back(row);
  times_.push_back(row.time);
  rolls_.push_back(row.roll);
  PrepareWindowStatistics(i);
  if (i == first_row_) {
    Initialize();
    rows_ = i + 1;
    stats_.rows = rows_ - first_row_;
    return;
  }
  const auto t0 = Clock::now();
  const int n = particles();
  UpdateParticles(row);
  const auto t1 = Clock::now();

  double sum = 0.0;
  for (const double w : weights_) sum += w;
  double sum_sq = 0.0;
  for (const double w : weights_) {
    const double wn = w / sum;
    sum_sq += wn * wn;
  }
  neff_ = 1.0 / sum_sq;
  if (!std::isfinite(sum) || !(sum > 0.0) || !std::isfinite(neff_)) ++stats_.degenerate_weight_rows;
  auto t2 = Clock::now();
  if (neff_ < options_.resample_neff_ratio * n) {
    Resample(sum);
  } else {
    for (double& w : weights_) w = w / sum;
  }
  const auto t3 = Clock::now();
  ComputeOutput();
  const auto t4 = Clock::now();
  ++rows_;
  stats_.rows = rows_ - first_row_;
  stats_.seconds_particles += Seconds(t0, t1);
  stats_.seconds_resampling += Seconds(t2, t3);
  stats_.seconds_output += Seconds(t1, t2) + Seconds(t3, t4);
}

// Stratified resampling: u_k = (k + U_k) / N; particle k copies the first particle whose
// cumulative normalised weight exceeds u_k. Copies keep the parent's unnormalised weight unless
// reset_weights_after_resampling.
void ParticleFilter::Resample(double sum) {
  const int n = particles();
  double cumulative = 0.0;
  for (int j = 0; j < n; ++j) {
    cumulative += weights_[j] / sum;
    scratch_cumulative_[j] = cumulative;
  }
  draws_->ResamplingUniforms(stats_.resamplings, n, scratch_u_.data());
  std::vector<int32_t> parents(n);
  int j = 0;
  for (int k = 0; k < n; ++k) {
    const double u = (k + scratch_u_[k]) / n;
    while (j < n - 1 && !(scratch_cumulative_[j] > u)) ++j;
    parents[k] = j;
  }
  // A parent drawn once hands its map over as it is; one drawn several times shares it, and then
  // no copy writes the shared nodes in place again.
  std::vector<int32_t> draws_of_parent(n, 0);
  for (int k = 0; k < n; ++k) ++draws_of_parent[parents[k]];
  next_particles_.resize(n);
  next_windows_.resize(windows_.size());
  next_weights_.resize(n);
  next_poses_.resize(n);
  const int W = options_.loop.window;
  for (int k = 0; k < n; ++k) {
    Particle& parent = particles_[parents[k]];
    Particle& child = next_particles_[k];
    child = parent;  // shares the closure history (and the map, below)
    if (draws_of_parent[parents[k]] > 1) child.map = maps_.Share(&parent.map);
    std::copy_n(windows_.begin() + static_cast<size_t>(parents[k]) * W, W,
                next_windows_.begin() + static_cast<size_t>(k) * W);
    next_weights_[k] = options_.reset_weights_after_resampling ? 1.0 / n : weights_[parents[k]];
    next_poses_[k] = poses_[parents[k]];
  }
  particles_.swap(next_particles_);
  weights_.swap(next_weights_);
  poses_.swap(next_poses_);
  windows_.swap(next_windows_);
  std::vector<const TerrainMap*> live(n);
  for (int k = 0; k < n; ++k) live[k] = &particles_[k].map;
  maps_.MaybeCollectGarbage(live);
  CollectClosureGarbage();
  resampling_rows_.push_back(rows_);
  resampling_parents_.push_back(std::move(parents));
  ++stats_.resamplings;
}

// Weighted mean; headings made continuous first: if mean(|h|) > |mean(|h|) - pi| every negative
// heading gets +2 pi (the reference's rule), then wrapped for output.
void ParticleFilter::ComputeOutput() {
  const int n = particles();
  double mean_abs = 0.0;
  for (const Pose2& pose : poses_) mean_abs += std::abs(pose.heading);
  mean_abs /= n;
  const bool shift = mean_abs > std::abs(mean_abs - common::kPi);
  double sum = 0.0;
  for (const double w : weights_) sum += w;
  Pose2 mean{0.0, 0.0, 0.0};
  for (int k = 0; k < n; ++k) {
    const Pose2& pose = poses_[k];
    const double wn = weights_[k] / sum;
    double h = pose.heading;
    if (shift && h < 0.0) h += common::kTwoPi;
    mean.north += wn * pose.north;
    mean.east += wn * pose.east;
    mean.heading += wn * h;
  }
  mean.heading = WrapOnce(mean.heading);
  mean_ = mean;
}

int ParticleFilter::BestParticle() const {
  int best = 0;
  for (int p = 1; p < particles(); ++p) {
    if (weights_[p] > weights_[best]) best = p;
  }
  return best;
}

std::vector<common::LoopClosure> ParticleFilter::LineageClosures(int particle) const {
  std::vector<common::LoopClosure> closures;
  for (uint32_t node = particles_[particle].history; node != 0;
       node = ClosureAt(node).parent) {
    closures.push_back(ClosureAt(node).closure);
  }
  std::reverse(closures.begin(), closures.end());
  return closures;
}

size_t ParticleFilter::UpdateLineageClosures(int particle, LineageClosureList* list) const {
  std::vector<uint32_t> suffix;  // nodes the list lacks, newest first
  size_t keep = 0;
  for (uint32_t node = particles_[particle].history; node != 0;
       node = ClosureAt(node).parent) {
    const ClosureNode& n = ClosureAt(node);
    const uint64_t id = static_cast<uint64_t>(n.closure.row) * particles_.size() + n.particle + 1;
    // A lineage has at most one closure per row, and the list is ordered by row.
    const auto at = std::lower_bound(
        list->closures.begin(), list->closures.end(), n.closure.row,
        [](const common::LoopClosure& c, int row) { return c.row < row; });
    const size_t k = static_cast<size_t>(at - list->closures.begin());
    if (k < list->closures.size() && at->row == n.closure.row && list->ids[k] == id) {
      keep = k + 1;
      break;
    }
    suffix.push_back(node);
  }
  list->closures.resize(keep);
  list->ids.resize(keep);
  for (size_t j = suffix.size(); j-- > 0;) {
    const ClosureNode& n = ClosureAt(suffix[j]);
    list->closures.push_back(n.closure);
    list->ids.push_back(static_cast<uint64_t>(n.closure.row) * particles_.size() + n.particle + 1);
  }
  return keep;
}

uint64_t ParticleFilter::ClosureHistoryId(int particle) const {
  const uint32_t head = particles_[particle].history;
  if (head == 0) return 0;
  // A particle accepts at most one closure a row: (row, particle) names the newest closure.
  const ClosureNode& node = ClosureAt(head);
  return static_cast<uint64_t>(node.closure.row) * particles_.size() + node.particle + 1;
}

ParticleFilter::Lineage ParticleFilter::ReplayLineage(int particle) const {
  // Which particle moved the lineage at each row: walk the resamplings backwards (a resampling
  // after row r means row r was moved by the parent).
  std::vector<int32_t> mover(rows_, particle);
  int index = particle;
  int r = static_cast<int>(resampling_parents_.size()) - 1;
  for (int row = rows_ - 1; row >= first_row_ + 1; --row) {
    while (r >= 0 && resampling_rows_[r] == row) {
      index = resampling_parents_[r][index];
      --r;
    }
    mover[row] = index;
  }
  // Re-trace one particle with the same draws and the same step code as the filter.
  // `index`: the particle that started the lineage.
  Lineage lineage;
  lineage.poses.resize(rows_ - first_row_);
  Core core;
  std::vector<double> window(options_.loop.window, -1.0);
  FullMap map;
  if (rows_ > first_row_) {
    RenderPriorMap(&map);
    core.pose = start_poses_[index];
    AddStartCell(core.pose, &core, &map);
    lineage.poses[0] = core.pose;
  }
  for (int row = first_row_ + 1; row < rows_; ++row) {
    double z1, z2;
    draws_->MotionNormals(row - first_row_, mover[row], &z1, &z2);
    Evaluation e;
    if (MoveAndAdvance(row, inputs_[row], z1, z2, &core, window.data(), &map)) {
      e = EnterCell(row, inputs_[row], &core, window.data(), &map);
    }
    if (e.accepted) lineage.closures.push_back({row, e.matched_row, e.correlation, e.n_above});
    lineage.poses[row - first_row_] = core.pose;
  }
  const double g = options_.cell_size_m;
  lineage.terrain.reserve(map.cells.size());
  for (const auto& [key, cell] : map.cells) {
    const int32_t cn = static_cast<int32_t>(static_cast<uint32_t>(key >> 32));
    const int32_t ce = static_cast<int32_t>(static_cast<uint32_t>(key & 0xFFFFFFFFu));
    lineage.terrain.push_back(
        {cn, ce, cn * g, ce * g, cell.value, cell.count, cell.decision.first_row});
  }
  std::sort(lineage.terrain.begin(), lineage.terrain.end(),
            [](const TerrainCellRecord& a, const TerrainCellRecord& b) {
              if (a.first_row != b.first_row) return a.first_row < b.first_row;
              if (a.cell_north != b.cell_north) return a.cell_north < b.cell_north;
              return a.cell_east < b.cell_east;
            });
  return lineage;
}

}  // namespace wheelslam::frontend
