// Runs a DR file through the wheelslam pipeline row by row, as rows would arrive from a vehicle,
// and writes the trajectories as `wheelslam run` does. Usage: consumer CONFIG OUT_DIR [KEY=VALUE]...
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <wheelslam/common/dr_io.h>
#include <wheelslam/common/trajectory_io.h>
#include <wheelslam/pipeline/pipeline.h>

int main(int argc, char** argv) try {
  using namespace wheelslam;
  if (argc < 3) return 2;
  const std::vector<std::string> overrides(argv + 3, argv + argc);
  const pipeline::PipelineOptions options = pipeline::LoadPipelineOptions(argv[1], overrides);
  const common::DrSequence dr = common::ReadDrFile(options.input.path, options.input.dr);
  pipeline::Pipeline run(options, dr.source);
  const int rows = pipeline::RowsToProcess(options.input, dr.rows.size());
  for (int i = 0; i < rows; ++i) run.AddRow(dr.rows[i]);
  const pipeline::PipelineResult result = run.Finish();
  const std::string out = argv[2];
  const std::pair<std::string, const common::Trajectory*> trajectories[] = {
      {"dr", &result.dead_reckoning}, {"filter", &result.filter}, {"best", &result.best},
      {"smoothed", &result.smoothed}};
  for (const auto& [name, trajectory] : trajectories) {
    if (trajectory->size() == 0) continue;  // smoothed: only with the back-end
    std::ofstream tum(out + "/trajectory_" + name + ".tum");
    common::WriteTum(tum, *trajectory);
  }
  std::cout << rows << " rows, " << result.closures.size() << " closures\n";
  return 0;
} catch (const std::exception& e) {
  std::cerr << "consumer: " << e.what() << "\n";
  return 1;
}
