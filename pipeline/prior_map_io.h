// A run folder as a terrain map for later drives (input.prior_maps, `wheelslam run --prior-map`):
// map_rows.csv, which every run with the back-end writes, holds each DR row the run processed with
// its smoothed pose: the roll profile laid along the smoothed trajectory (not the best particle's,
// which the filter's own drift bends), in the run's frame. The front-end renders the cells from it
// with the later run's own cell size (frontend::ParticleFilter::SetPriorMap).
#pragma once

#include <istream>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "common/dr_types.h"
#include "common/geodetic.h"
#include "common/loop_closure.h"
#include "common/pose2.h"
#include "common/trajectory_io.h"
#include "frontend/frontend_options.h"
#include "frontend/prior_map.h"

namespace wheelslam::pipeline {

/// One earlier drive of a map: its DR rows and their smoothed poses.
struct MapDrive {
  std::string folder;                ///< the run folder it was read from
  std::vector<common::DrRow> rows;   ///< as the run read them (row 0's heading column as given)
  std::vector<common::Pose2> poses;  ///< smoothed, one per row, in the map's frame
  /// The drive's identity: SHA-256 of its DR rows (the four values' bits, little-endian), the same
  /// in every folder that holds it (a joint run's joint_map/K of it).
  std::string dr_sha256;
};

/// A prior map as a run names it (prior_maps.csv: `map,folder,rows,dr_sha256`, written by a run
/// in prior maps): which drive each of its maps was, wherever its folder is now.
struct MapIdentity {
  std::string folder;
  int rows = -1;          ///< -1: unknown (a run that named its maps only in its config)
  std::string dr_sha256;  ///< "" where unknown
};

/// The header of prior_maps.csv.
inline constexpr const char* kPriorMapsHeader = "map,folder,rows,dr_sha256";

/// prior_maps.csv: one line per map, in order (1, 2, ...).
void WritePriorMaps(std::ostream& out, const std::vector<MapIdentity>& maps);

/// The identity of a map drive as read.
MapIdentity IdentityOf(const MapDrive& drive);

/// The header of map_rows.csv.
inline constexpr const char* kMapRowsHeader =
    "row,time,distance,heading_increment,roll,north,east,heading";

/// map_rows.csv: one line per row, the DR values in the shortest form that reads back as the same
/// double, the pose as trajectories.csv writes it. `rows` holds at least smoothed.size() rows.
void WriteMapRows(std::ostream& out, const std::vector<common::DrRow>& rows,
                  const common::Trajectory& smoothed);

/// Reads FOLDER/map_rows.csv. Throws common::DataError naming the file (and the line) for a
/// folder that is not a map, a header that differs, a line of another column count, a value that
/// is not a finite number, rows out of order, time going backwards, a negative distance, a roll
/// beyond +-90 deg, a pose beyond 10,000 km of the origin or a heading beyond +-360 deg, and
/// fewer than 2 rows.
MapDrive ReadMapFolder(const std::string& folder);
/// The same from a stream; `path` names it in the errors.
MapDrive ReadMapRows(std::istream& in, const std::string& path);

/// The front-end's view of the drives: their rolls along their poses.
frontend::PriorMap PriorMapOf(const std::vector<MapDrive>& drives);

/// Joint smoothing (input.joint_prior_maps): what a map drive's run was given and found, from
/// its folder's loops.csv and config_effective.yaml.
struct MapHistory {
  /// The closures of its final lineage on its own rows (loops.csv's rows >= 0); a matched row
  /// below 0 lies in its own prior maps (`maps`), counted as its run counted them.
  std::vector<common::LoopClosure> closures;
  /// The maps it was localized in, in order: its prior_maps.csv, or without one its
  /// input.prior_maps (folders only).
  std::vector<MapIdentity> maps;
  common::Pose2 start;            ///< its start: input.initial_pose and its initial heading
  frontend::StartOptions start_stds;  ///< ... and how well its run was told it (0: exactly)
};

/// Reads `drive.folder`'s loops.csv, config_effective.yaml and (where it was localized in maps and
/// the run wrote one) prior_maps.csv. Throws common::DataError naming the file (and the line) for
/// a missing file, a header without the columns it reads, or a value that is not a number;
/// common::ConfigError for a bad config.
MapHistory ReadMapHistory(const MapDrive& drive);

/// Where a map folder's frame sits on the earth, if its run was geo-referenced: its run's
/// input.origin (config_effective.yaml), or for a run localized in maps (prior_maps.csv) its first
/// map's, whose frame its rows are in. Throws common::DataError where that map's folder is gone.
std::optional<common::GeoOrigin> MapFrameOrigin(const std::string& folder);

/// A drive's start in a geo-referenced map's frame from the two origins: where its origin lies
/// (north, east), and the turn of its frame's north axis in the map's (heading, to add to its
/// initial heading).
common::Pose2 StartOfOrigin(const common::GeoOrigin& own, const common::GeoOrigin& map);

/// The folder names a joint run gives the new map's drives (PipelineResult::joint_map): the
/// prior map k (1, 2, ... in the order given) in joint_map/K.
std::string JointMapFolder(size_t k);

/// FOLDER/config_effective.yaml with input.prior_maps replaced by `maps`' folders (the new map's
/// folders of the drives it was localized in).
std::string ConfigWithMaps(const std::string& folder, const std::vector<MapIdentity>& maps);

}  // namespace wheelslam::pipeline
