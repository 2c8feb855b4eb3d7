// The output files of a run (run_outputs.h).
#include "pipeline/run_outputs.h"

#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <thread>

#include "backend/g2o_io.h"
#include "backend/smoother_io.h"
#include "common/angles.h"
#include "common/geo_options.h"
#include "pipeline/prior_map_io.h"

namespace wheelslam::pipeline {

using common::Format;

void WriteTrajectoriesCsv(
    std::ostream& out,
    const std::vector<std::pair<std::string, const common::Trajectory*>>& columns) {
  common::TextWriter csv(out);
  csv.Text("row,time");
  for (const auto& [name, trajectory] : columns) {
    csv.Text("," + name + "_north," + name + "_east," + name + "_heading");
  }
  csv.Char('\n');
  const common::Trajectory& first = *columns.front().second;
  for (size_t i = 0; i < first.size(); ++i) {
    csv.Int(static_cast<long long>(i));
    csv.Char(',');
    csv.Fixed(first.times[i], 6);
    for (const auto& column : columns) csv.PoseColumns(column.second->poses[i]);
    csv.Char('\n');
  }
}

std::string CovarianceCsv(const std::vector<double>& times,
                          const std::vector<Eigen::Matrix3d>& covariances) {
  std::string csv = "row,time,cov_nn,cov_ne,cov_nh,cov_ee,cov_eh,cov_hh\n";
  for (size_t i = 0; i < times.size() && i < covariances.size(); ++i) {
    const Eigen::Matrix3d& c = covariances[i];
    csv += std::to_string(i) + ',';
    common::AppendFixed(&csv, times[i], 6);
    for (const double v : {c(0, 0), c(0, 1), c(0, 2), c(1, 1), c(1, 2), c(2, 2)}) {
      csv += ',';
      common::AppendGeneral(&csv, v, 9);
    }
    csv += '\n';
  }
  return csv;
}

void WriteTerrainCsv(std::ostream& csv, const std::vector<frontend::TerrainCellRecord>& cells) {
  csv << "cell_north,cell_east,center_north,center_east,bank,visits,first_row\n";
  for (const frontend::TerrainCellRecord& c : cells) {
    csv << c.cell_north << ',' << c.cell_east
        << Format(",%.3f,%.3f,%.9f,", c.center_north, c.center_east, c.bank) << c.visits << ','
        << c.first_row << '\n';
  }
}

namespace {

// The graph in g2o's convention (a right-handed plane, as the TUM files): x = east, y = north,
// theta counter-clockwise from east = pi/2 - heading. A relative pose's forward component stays,
// its rightward one becomes leftward and its heading turn changes sign, so the information
// matrix is J I J with J = diag(1, -1, -1).
backend::G2oGraph InG2oConvention(const backend::G2oGraph& graph) {
  backend::G2oGraph g = graph;
  for (common::Pose2& p : g.poses) {
    p = {p.east, p.north, common::WrapAngle(0.5 * M_PI - p.heading)};
  }
  const Eigen::Vector3d sign(1.0, -1.0, -1.0);
  for (common::RelativePoseConstraint& e : g.edges) {
    e.measurement = {e.measurement.north, -e.measurement.east, -e.measurement.heading};
    e.information = (sign * sign.transpose()).cwiseProduct(e.information);
  }
  return g;
}

}  // namespace

void WriteFinalGraph(std::ostream& out, const PipelineResult& result) {
  const backend::FinalGraph& g = result.graph;
  int loops = 0, marked = 0;
  for (size_t k = 0; k < g.graph.edges.size(); ++k) {
    if (!g.graph.edges[k].is_loop) continue;
    ++loops;
    marked += std::string(backend::LoopStatus(g.results[k])) != "used" ? 1 : 0;
  }
  // Fixed: vertex 0 (the gauge), or in a prior map its held rows and the start priors' anchors
  // (a start prior: an edge from an anchor at its node's own row).
  std::string fixed;
  int fixed_count = 0, priors = 0;
  for (size_t v = 0; v < g.graph.fixed.size(); ++v) {
    if (!g.graph.fixed[v]) continue;
    fixed += (fixed_count++ == 0 ? "" : ", ") + std::to_string(v);
  }
  for (const common::RelativePoseConstraint& e : g.graph.edges) {
    priors += !e.is_loop && g.node_rows[e.from] == g.node_rows[e.to] ? 1 : 0;
  }
  out << "# wheelslam run: the back-end's final pose graph, " << g.graph.ids.size()
      << " vertices (the solution; " << (fixed_count == 1 ? "vertex " : "vertices ") << fixed
      << " fixed), " << g.graph.edges.size() - loops - priors << " odometry edges, "
      << (priors > 0 ? std::to_string(priors) + " start-prior edges, " : std::string()) << loops
      << " loop factors (" << marked << " rejected or down-weighted, marked LOOP_STATUS)\n";
  out << "# frame: g2o's right-handed plane, x = east [m], y = north [m], theta counter-clockwise "
         "from east [rad] (= pi/2 - heading), as the TUM files\n";
  out << "# VERTEX_ROWS";
  for (const int row : g.node_rows) out << ' ' << row;
  out << '\n';
  const backend::G2oGraph graph = InG2oConvention(g.graph);
  backend::WriteG2o(out, graph, graph.poses, &g.results);
}

void WriteRunOutputs(const PipelineResult& result, const std::vector<common::DrRow>& rows,
                     common::OutputSet* out) {
  std::vector<std::pair<std::string, const common::Trajectory*>> columns = {
      {"dr", &result.dead_reckoning}, {"filter", &result.filter}, {"best", &result.best}};
  if (result.has_smoothed) columns.push_back({"smoothed", &result.smoothed});
  // The large text files are written on two threads (a few MB of numbers for long runs).
  std::ostream& dr_tum = out->Open("trajectory_dr.tum");
  std::ostream& filter_tum = out->Open("trajectory_filter.tum");
  std::ostream& best_tum = out->Open("trajectory_best.tum");
  std::ostream* smoothed_tum = result.has_smoothed ? &out->Open("trajectory_smoothed.tum") : nullptr;
  std::ostream& trajectories_csv = out->Open("trajectories.csv");
  std::exception_ptr writer_error;
  std::thread writer([&] {
    try {
      WriteTrajectoriesCsv(trajectories_csv, columns);
      if (smoothed_tum != nullptr) common::WriteTum(*smoothed_tum, result.smoothed);
    } catch (...) {
      writer_error = std::current_exception();
    }
  });
  try {
    common::WriteTum(dr_tum, result.dead_reckoning);
    common::WriteTum(filter_tum, result.filter);
    common::WriteTum(best_tum, result.best);
  } catch (...) {
    writer.join();
    throw;
  }
  writer.join();
  if (writer_error) std::rethrow_exception(writer_error);
  // A row below 0 is a prior map's (PipelineResult::closures).
  const backend::RowTime time = [&rows, &result](int row) {
    return row >= 0 ? rows[row].time : result.map_times[row + result.map_times.size()];
  };
  if (result.has_smoothed) {
    backend::WriteLoopsCsv(out->Open("loops.csv"), result.closure_reports, time);
    backend::WriteLoopConstraintsCsv(out->Open("loop_constraints.csv"), result.loops, time);
    backend::WriteRevisitsCsv(out->Open("revisits.csv"), result.revisit_reports);
  } else {
    backend::WriteLoopsCsv(out->Open("loops.csv"), result.closures, time);
  }
  if (result.has_smoothed) WriteMapRows(out->Open("map_rows.csv"), rows, result.smoothed);
  if (!result.prior_maps.empty()) WritePriorMaps(out->Open("prior_maps.csv"), result.prior_maps);
  for (size_t k = 0; k < result.joint_map.size(); ++k) {
    // The new map of a joint solve: each prior map's drive again, a map folder of its own (its
    // closures and config as its run wrote them, its maps the new map's folders of them).
    const PipelineResult::JointMapDrive& drive = result.joint_map[k];
    const std::string folder = JointMapFolder(k + 1);
    WriteMapRows(out->Open(folder + "/map_rows.csv"), drive.rows, drive.smoothed);
    std::ifstream loops((std::filesystem::path(drive.folder) / "loops.csv").string());
    out->Open(folder + "/loops.csv") << loops.rdbuf();
    std::vector<MapIdentity> maps = drive.maps;
    for (MapIdentity& m : maps) {
      if (std::filesystem::path(m.folder).is_relative()) {
        m.folder = (std::filesystem::absolute(out->dir()) / m.folder).lexically_normal().string();
      }
    }
    out->Write(folder + "/config_effective.yaml", ConfigWithMaps(drive.folder, maps));
    if (!maps.empty()) WritePriorMaps(out->Open(folder + "/prior_maps.csv"), maps);
  }
  if (result.has_smoothed && !result.covariances.empty()) {
    out->Write("covariance_smoothed.csv", CovarianceCsv(result.filter.times, result.covariances));
  }
  WriteTerrainCsv(out->Open("terrain_map.csv"), result.terrain);
}

void WriteGeoOutputs(const PipelineResult& result, const common::GeoOrigin& origin,
                     double cell_size_m, common::OutputSet* out) {
  std::vector<common::GeoTrack> tracks;
  const std::pair<const char*, const common::Trajectory*> named[] = {
      {"dr", &result.dead_reckoning}, {"filter", &result.filter}, {"best", &result.best},
      {"smoothed", result.has_smoothed ? &result.smoothed : nullptr}};
  for (const auto& [name, trajectory] : named) {
    if (trajectory != nullptr) tracks.push_back({name, trajectory, common::TrackColor(name)});
  }
  std::vector<common::GeoCell> cells;
  cells.reserve(result.terrain.size());
  for (const frontend::TerrainCellRecord& c : result.terrain) {
    cells.push_back({c.center_north, c.center_east, cell_size_m, c.bank, c.visits});
  }
  common::WriteGeoFiles(out, "trajectories", "wheelslam run", origin, tracks, cells);
}

}  // namespace wheelslam::pipeline
