// The extension `wheelslam._core` (pybind11) under the Python package `wheelslam`
// (python/src/wheelslam/__init__.py, which gives it paths, dict overrides, named arrays, signatures
// and docstrings): the pipeline (pipeline/pipeline.h) on numpy arrays or a DR file, Ctrl-C
// checked while it runs, the trajectories, closures and terrain map as numpy arrays, the config
// as a dict, and the output folder of `wheelslam run`. See python/README.md.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backend/smoother_io.h"
#include "common/geo_options.h"
#include "common/config.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/output_set.h"
#include "pipeline/pipeline.h"
#include "pipeline/run_outputs.h"

namespace py = pybind11;

namespace wheelslam::python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// The effective config of a run with its options (what `wheelslam run --config FILE --set ...`
/// reads).
struct Options {
  common::Config config;
  pipeline::PipelineOptions options;
};

// A YAML scalar as the Python value a reader expects: bool, int, float or str (as summary.json).
py::object ScalarToPython(const std::string& s) {
  if (s == "true") return py::bool_(true);
  if (s == "false") return py::bool_(false);
  char* end = nullptr;
  const long long i = std::strtoll(s.c_str(), &end, 10);
  if (!s.empty() && *end == '\0') return py::int_(i);
  const double d = std::strtod(s.c_str(), &end);
  if (!s.empty() && *end == '\0') return py::float_(d);
  return py::str(s);
}

py::object YamlToPython(const YAML::Node& node) {
  if (node.IsMap()) {
    py::dict d;
    for (const auto& kv : node) d[py::str(kv.first.as<std::string>())] = YamlToPython(kv.second);
    return std::move(d);
  }
  if (node.IsSequence()) {
    py::list l;
    for (const auto& v : node) l.append(YamlToPython(v));
    return std::move(l);
  }
  if (!node.IsScalar()) return py::none();
  return ScalarToPython(node.Scalar());
}

std::shared_ptr<Options> LoadOptions(const std::string& path, const std::vector<std::string>& set) {
  auto o = std::make_shared<Options>();
  o->options = pipeline::LoadPipelineOptions(path, set, &o->config);
  return o;
}

std::shared_ptr<Options> OptionsFromYaml(const std::string& yaml, const std::vector<std::string>& set) {
  auto o = std::make_shared<Options>();
  o->config = common::Config::FromString(yaml, "<yaml>");
  for (const std::string& assignment : set) o->config.Override(assignment);
  o->options = pipeline::ReadPipelineOptions(o->config);
  o->config.CheckAllKeysUsed();
  return o;
}

// DR rows from an (N, 4) array: time [s], distance increment [m], heading increment [rad], roll.
common::DrSequence RowsFromArray(const Array& a, const std::string& source) {
  if (a.ndim() != 2 || a.shape(1) != 4) {
    throw common::DataError(source + ": expected an (N, 4) array (time, distance, heading "
                            "increment, roll), got " + std::to_string(a.ndim()) + " dimensions" +
                            (a.ndim() == 2 ? " of width " + std::to_string(a.shape(1)) : ""));
  }
  common::DrSequence dr;
  dr.source = source;
  dr.rows.resize(a.shape(0));
  const auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    dr.rows[i] = {v(i, 0), v(i, 1), v(i, 2), v(i, 3)};
  }
  common::ValidateDrRows(dr.rows, source);
  return dr;
}

// (N, 4): time, north, east, heading.
Array TrajectoryArray(const common::Trajectory& t) {
  Array a({static_cast<py::ssize_t>(t.size()), py::ssize_t{4}});
  auto m = a.mutable_unchecked<2>();
  for (size_t i = 0; i < t.size(); ++i) {
    m(i, 0) = t.times[i];
    m(i, 1) = t.poses[i].north;
    m(i, 2) = t.poses[i].east;
    m(i, 3) = t.poses[i].heading;
  }
  return a;
}

template <typename T, typename F>
py::array_t<T> Column(size_t n, F f) {
  py::array_t<T> a(static_cast<py::ssize_t>(n));
  auto m = a.template mutable_unchecked<1>();
  for (size_t i = 0; i < n; ++i) m(i) = f(i);
  return a;
}

/// A finished run: the PipelineResult, the rows it ran on (their times name the closures) and
/// the options it ran with (the effective config and input.origin of its output folder).
struct Result {
  pipeline::PipelineResult result;
  std::vector<common::DrRow> rows;
  std::shared_ptr<Options> options;
};

py::dict Closures(const Result& r) {
  // loops.csv's columns (the back-end's when it ran).
  py::dict d;
  const auto& rows = r.rows;
  if (r.result.has_smoothed) {
    const auto& c = r.result.closure_reports;
    d["row"] = Column<long long>(c.size(), [&](size_t i) { return c[i].closure.row; });
    d["time"] = Column<double>(c.size(), [&](size_t i) { return rows[c[i].closure.row].time; });
    d["matched_row"] = Column<long long>(c.size(), [&](size_t i) { return c[i].closure.matched_row; });
    d["matched_time"] =
        Column<double>(c.size(), [&](size_t i) { return rows[c[i].closure.matched_row].time; });
    d["correlation"] = Column<double>(c.size(), [&](size_t i) { return c[i].closure.correlation; });
    d["n_above"] = Column<long long>(c.size(), [&](size_t i) { return c[i].closure.n_above; });
    d["revisit"] = Column<long long>(c.size(), [&](size_t i) { return c[i].revisit; });
    d["weight"] = Column<double>(c.size(), [&](size_t i) { return c[i].weight; });
    d["rejected"] = Column<bool>(c.size(), [&](size_t i) { return c[i].rejected; });
    py::list status;
    for (const auto& x : c) status.append(x.status);
    d["status"] = status;
  } else {
    const auto& c = r.result.closures;
    d["row"] = Column<long long>(c.size(), [&](size_t i) { return c[i].row; });
    d["time"] = Column<double>(c.size(), [&](size_t i) { return rows[c[i].row].time; });
    d["matched_row"] = Column<long long>(c.size(), [&](size_t i) { return c[i].matched_row; });
    d["matched_time"] = Column<double>(c.size(), [&](size_t i) { return rows[c[i].matched_row].time; });
    d["correlation"] = Column<double>(c.size(), [&](size_t i) { return c[i].correlation; });
    d["n_above"] = Column<long long>(c.size(), [&](size_t i) { return c[i].n_above; });
  }
  return d;
}

py::dict Terrain(const Result& r) {
  const auto& c = r.result.terrain;
  py::dict d;
  d["cell_north"] = Column<long long>(c.size(), [&](size_t i) { return c[i].cell_north; });
  d["cell_east"] = Column<long long>(c.size(), [&](size_t i) { return c[i].cell_east; });
  d["center_north"] = Column<double>(c.size(), [&](size_t i) { return c[i].center_north; });
  d["center_east"] = Column<double>(c.size(), [&](size_t i) { return c[i].center_east; });
  d["bank"] = Column<double>(c.size(), [&](size_t i) { return c[i].bank; });
  d["visits"] = Column<long long>(c.size(), [&](size_t i) { return c[i].visits; });
  d["first_row"] = Column<long long>(c.size(), [&](size_t i) { return c[i].first_row; });
  return d;
}

py::dict Counts(const Result& r) {
  const pipeline::PipelineResult& x = r.result;
  py::dict d;
  d["rows"] = x.filter.size();
  d["resamplings"] = x.stats.resamplings;
  d["evaluations"] = x.stats.evaluations;
  d["accepted_closures"] = x.stats.accepted;
  d["best_lineage_closures"] = x.closures.size();
  d["final_neff"] = x.final_neff;
  d["best_particle"] = x.best_particle;
  if (x.has_smoothed) {
    const backend::SolveStatistics s = backend::SummarizeSolves(x.solves);
    d["optimizations"] = s.solves;
    d["loop_constraints"] = s.num_loops;
    d["loop_constraints_rejected"] = s.num_rejected;
  }
  return d;
}

// The output folder of `wheelslam run` through the same writers: the result files, the KML and
// GeoJSON files with input.origin, config_effective.yaml, solves.csv with the back-end and
// `summary_json` (the caller's summary.json). Replaced as a whole, under the CLI's rule: an
// existing folder must be empty or hold the output of a run (common::OutputFolderKind).
void WriteOutputs(const Result& r, const std::string& directory, const std::string& summary_json) {
  common::OutputSet out(directory, "run", "directory");
  pipeline::WriteRunOutputs(r.result, r.rows, &out);
  const pipeline::PipelineOptions& options = r.options->options;
  if (r.result.geo_origin) {
    pipeline::WriteGeoOutputs(r.result, *r.result.geo_origin, options.frontend.cell_size_m, &out);
  }
  out.Write("config_effective.yaml", r.options->config.EffectiveYaml());
  if (r.result.has_smoothed) backend::WriteSolvesCsv(out.Open("solves.csv"), r.result.solves);
  out.Write("summary.json", summary_json);
  out.Commit();
}

// Raised out of RunPipeline's progress callback when Python has a pending signal (Ctrl-C): the
// Python error is set again once the GIL is back.
struct Interrupted {};

std::shared_ptr<Result> RunRows(std::shared_ptr<Options> o, common::DrSequence dr) {
  auto r = std::make_shared<Result>();
  r->options = o;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    // Every 64 rows (about 1 ms at 100 particles) the interpreter's signal handlers run.
    const auto check_signals = [&interrupted](const pipeline::RunProgress& p) {
      if (p.done % 64 != 0) return;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        throw Interrupted{};
      }
    };
    try {
      r->result = pipeline::RunPipeline(o->options, dr, check_signals);
    } catch (const Interrupted&) {
    }
  }
  if (interrupted) throw py::error_already_set();
  const int n = static_cast<int>(r->result.filter.size());
  dr.rows.resize(n);
  r->rows = std::move(dr.rows);
  return r;
}

/// Streaming from Python: rows as they arrive.
class StreamingPipeline {
 public:
  explicit StreamingPipeline(std::shared_ptr<Options> options)
      : options_(std::move(options)), pipeline_(options_->options, "rows") {}
  void AddRow(double time, double distance, double heading_increment, double roll) {
    const common::DrRow row{time, distance, heading_increment, roll};
    pipeline_.AddRow(row);
    rows_.push_back(row);
  }
  void AddRows(const Array& a) {
    const common::DrSequence dr = RowsFromArray(a, "rows");
    for (const common::DrRow& row : dr.rows) AddRow(row.time, row.distance, row.heading_increment, row.roll);
  }
  int rows() const { return pipeline_.rows(); }
  py::tuple Pose(const common::Pose2& p) const { return py::make_tuple(p.north, p.east, p.heading); }
  py::tuple FilterPose() const { return Pose(pipeline_.FilterPose()); }
  py::tuple BestPose() const { return Pose(pipeline_.BestPose()); }
  py::tuple SmoothedPose() const { return Pose(pipeline_.SmoothedPose()); }
  py::tuple DeadReckoningPose() const { return Pose(pipeline_.DeadReckoningPose()); }
  std::shared_ptr<Result> Finish() {
    auto r = std::make_shared<Result>();
    r->result = pipeline_.Finish();
    r->rows = std::move(rows_);
    r->options = options_;
    return r;
  }

 private:
  std::shared_ptr<Options> options_;
  pipeline::Pipeline pipeline_;
  std::vector<common::DrRow> rows_;
};

}  // namespace
}  // namespace wheelslam::python

// The extension's names are private to the package: python/src/wheelslam/__init__.py documents and
// types the public API (and _core.pyi these).
PYBIND11_MODULE(_core, m) {
  using namespace wheelslam;
  using namespace wheelslam::python;
  m.doc() = "wheelslam._core: the C++ pipeline behind the wheelslam package (use wheelslam)";
  m.attr("__version__") = WHEELSLAM_VERSION;
  py::register_exception<common::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<common::DataError>(m, "DataError", PyExc_ValueError);

  py::class_<Options, std::shared_ptr<Options>>(m, "Options")
      .def(py::init(&LoadOptions), py::arg("config"), py::arg("overrides"))
      .def_static("from_yaml", &OptionsFromYaml, py::arg("yaml"), py::arg("overrides"))
      .def_property_readonly("config",
                             [](const Options& o) { return YamlToPython(o.config.Effective()); })
      .def_property_readonly("yaml", [](const Options& o) { return o.config.EffectiveYaml(); })
      .def_property_readonly("input_path", [](const Options& o) { return o.options.input.path; })
      .def("rows_to_process", [](const Options& o, size_t rows) {
        return pipeline::RowsToProcess(o.options.input, rows);
      }, py::arg("rows_in_file"));

  py::class_<Result, std::shared_ptr<Result>>(m, "Result")
      .def_property_readonly("dead_reckoning", [](const Result& r) { return TrajectoryArray(r.result.dead_reckoning); })
      .def_property_readonly("filter", [](const Result& r) { return TrajectoryArray(r.result.filter); })
      .def_property_readonly("best", [](const Result& r) { return TrajectoryArray(r.result.best); })
      .def_property_readonly("smoothed", [](const Result& r) -> py::object {
        if (!r.result.has_smoothed) return py::none();
        return TrajectoryArray(r.result.smoothed);
      })
      .def_property_readonly("joint_map",
                             [](const Result& r) {
                               py::list maps;
                               for (const auto& m : r.result.joint_map) {
                                 maps.append(TrajectoryArray(m.smoothed));
                               }
                               return maps;
                             })
      .def_property_readonly("closures", &Closures)
      .def_property_readonly("terrain", &Terrain)
      .def_property_readonly("counts", &Counts)
      .def_property_readonly("options", [](const Result& r) { return r.options; })
      .def("write", &WriteOutputs, py::arg("directory"), py::arg("summary_json"));

  m.def("run", [](std::shared_ptr<Options> options, py::object rows) {
        if (rows.is_none()) {
          if (options->options.input.path.empty()) {
            throw common::ConfigError("input.path: no DR file (set it, or pass rows)");
          }
          common::DrSequence dr;
          {
            py::gil_scoped_release release;
            dr = common::ReadDrFile(options->options.input.path, options->options.input.dr);
          }
          return RunRows(options, std::move(dr));
        }
        return RunRows(options, RowsFromArray(rows.cast<Array>(), "rows"));
      }, py::arg("options"), py::arg("rows"));
  m.def("read_dr", [](const std::string& path) {
        const common::DrSequence dr = common::ReadDrFile(path);
        Array a({static_cast<py::ssize_t>(dr.rows.size()), py::ssize_t{4}});
        auto v = a.mutable_unchecked<2>();
        for (size_t i = 0; i < dr.rows.size(); ++i) {
          v(i, 0) = dr.rows[i].time;
          v(i, 1) = dr.rows[i].distance;
          v(i, 2) = dr.rows[i].heading_increment;
          v(i, 3) = dr.rows[i].roll;
        }
        return a;
      }, py::arg("path"));

  py::class_<StreamingPipeline>(m, "Pipeline")
      .def(py::init<std::shared_ptr<Options>>(), py::arg("options"))
      .def("add_row", &StreamingPipeline::AddRow, py::arg("time"), py::arg("distance"),
           py::arg("heading_increment"), py::arg("roll"))
      .def("add_rows", &StreamingPipeline::AddRows, py::arg("rows"))
      .def_property_readonly("rows", &StreamingPipeline::rows)
      .def_property_readonly("filter_pose", &StreamingPipeline::FilterPose)
      .def_property_readonly("best_pose", &StreamingPipeline::BestPose)
      .def_property_readonly("smoothed_pose", &StreamingPipeline::SmoothedPose)
      .def_property_readonly("dead_reckoning_pose", &StreamingPipeline::DeadReckoningPose)
      .def("finish", &StreamingPipeline::Finish);
}
