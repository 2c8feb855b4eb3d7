// summary.json of `wheelslam run` (run_summary.h).
#include "apps/run_summary.h"

#include <cmath>
#include <cstdlib>

#include "apps/build_info.h"
#include "apps/command.h"
#include "backend/smoother_io.h"
#include "common/angles.h"

namespace wheelslam::apps {
namespace {

nlohmann::json YamlToJson(const YAML::Node& node) {
  if (node.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& kv : node) j[kv.first.as<std::string>()] = YamlToJson(kv.second);
    return j;
  }
  if (node.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& v : node) j.push_back(YamlToJson(v));
    return j;
  }
  if (!node.IsScalar()) return nullptr;
  const std::string s = node.Scalar();
  if (s == "true") return true;
  if (s == "false") return false;
  char* end = nullptr;
  const long long i = std::strtoll(s.c_str(), &end, 10);
  if (!s.empty() && *end == '\0') return i;
  const double d = std::strtod(s.c_str(), &end);
  if (!s.empty() && *end == '\0') return d;
  return s;
}

// The back-end's counts and solve totals (the per-solve lines are solves.csv's).
void AddBackendSummary(const pipeline::PipelineResult& result, nlohmann::json* summary,
                       nlohmann::json* warnings) {
  const backend::SolveStatistics solve = backend::SummarizeSolves(result.solves);
  (*summary)["counts"]["loop_constraints"] = solve.num_loops;
  (*summary)["counts"]["loop_constraints_rejected"] = solve.num_rejected;
  (*summary)["counts"]["optimizations"] = solve.solves;
  (*summary)["backend"] = {{"solves", solve.solves},
                           {"iterations", solve.iterations},
                           {"max_iterations_per_solve", solve.max_iterations},
                           {"not_converged", solve.not_converged},
                           {"seconds", solve.seconds},
                           {"max_solve_seconds", solve.max_seconds},
                           {"median_resolve_seconds", solve.median_resolve_seconds},
                           {"final_solve_seconds", solve.final_seconds},
                           {"final_iterations", solve.final_iterations},
                           {"num_nodes", solve.num_nodes}};
  // The constant heading-rate bias state (backend.odometry.heading_drift_std_deg_per_100m; 0
  // where off).
  const backend::FinalGraph& graph = result.graph;
  (*summary)["backend"]["heading_drift_deg_per_100m"] =
      common::RadToDeg(graph.heading_drift_rad_per_m) * 100.0;
  // The revisits' variance factor of the odometry's heading noise, and the one applied
  // (backend.odometry.heading_noise_from_revisits; 1: the configured noise).
  const backend::VarianceFactor& estimate = graph.heading_noise_estimate;
  (*summary)["backend"]["heading_noise"] = {{"factor_applied", graph.heading_noise_factor},
                                            {"factor_estimate", estimate.factor},
                                            {"log_factor_std", estimate.log_std},
                                            {"revisits", estimate.revisits},
                                            {"pass_pairs", estimate.pass_pairs},
                                            {"at_search_bound", estimate.at_search_bound}};
  if (graph.batch_check_max_m >= 0.0) {
    (*summary)["backend"]["batch_check_max_m"] = graph.batch_check_max_m;
    (*summary)["backend"]["batch_check_row"] = graph.batch_check_row;
    (*summary)["backend"]["batch_check_output_cost"] = graph.batch_check_output_cost;
    (*summary)["backend"]["batch_check_cost"] = graph.batch_check_cost;
  }
  if (solve.not_converged > 0) {
    warnings->push_back(std::to_string(solve.not_converged) +
                        " back-end solves stopped at their iteration cap");
  }
}

}  // namespace

nlohmann::json RunSummary(const RunRecord& run) {
  const pipeline::PipelineResult& result = *run.result;
  const pipeline::PipelineOptions& options = *run.options;
  const frontend::FilterStats& stats = result.stats;
  nlohmann::json summary;
  summary["command"] = "run";  // the output folder's kind (common::OutputFolderKind)
  summary["version"] = Version();
  summary["provenance"] = Provenance(run.input_path);
  summary["config"] = YamlToJson(run.config->Effective());
  summary["input"] = {{"path", run.input_path},
                      {"rows_in_file", run.rows_in_file},
                      {"rows_processed", run.rows_processed}};
  if (run.rows_resampled > 0) summary["input"]["rows_resampled"] = run.rows_resampled;
  summary["seed"] = options.frontend.seed;
  summary["counts"] = {{"rows", run.rows_processed},
                       {"particles", options.frontend.particles},
                       {"resamplings", stats.resamplings},
                       {"evaluations", stats.evaluations},
                       {"accepted_closures", stats.accepted},
                       {"best_lineage_closures", result.closures.size()},
                       {"loop_constraints", 0},
                       {"loop_constraints_rejected", 0},
                       {"optimizations", 0}};
  nlohmann::json warnings = nlohmann::json::array();
  if (stats.degenerate_weight_rows > 0) {
    warnings.push_back(std::to_string(stats.degenerate_weight_rows) +
                       " rows with weights summing to zero or overflowing");
  }
  if (result.has_smoothed) AddBackendSummary(result, &summary, &warnings);
  if (!result.prior_maps.empty()) {
    // The drives the run was localized in (prior_maps.csv) and, joint, the maps' own closures.
    nlohmann::json maps = nlohmann::json::array();
    for (const pipeline::MapIdentity& m : result.prior_maps) {
      maps.push_back({{"folder", m.folder}, {"rows", m.rows}, {"dr_sha256", m.dr_sha256}});
    }
    summary["prior_maps"] = maps;
  }
  if (!result.joint_map.empty()) {
    summary["joint_map"] = {{"drives", result.joint_map.size()},
                            {"map_closures", result.joint_closures},
                            {"map_closures_left_out", result.joint_left_out}};
    if (result.joint_left_out > 0) {
      warnings.push_back(std::to_string(result.joint_left_out) +
                         " closures of the maps against their own maps left out of the joint "
                         "solve: those maps were not given before them");
    }
  }
  summary["warnings"] = warnings;
  summary["final_neff"] = result.final_neff;
  summary["best_particle"] = {{"index", result.best_particle},
                              {"weight", result.best_weight},
                              {"closures", result.best_particle_closures}};
  summary["timings_s"] = {{"read_input", run.seconds_read},
                          {"frontend", result.seconds_frontend},
                          {"frontend_particles", stats.seconds_particles},
                          {"frontend_resampling", stats.seconds_resampling},
                          {"frontend_output", stats.seconds_output},
                          {"backend", result.seconds_backend},
                          {"write_outputs", run.seconds_write},
                          {"total", std::chrono::duration<double>(
                                        std::chrono::steady_clock::now() - run.start)
                                        .count()}};
  return summary;
}

}  // namespace wheelslam::apps
