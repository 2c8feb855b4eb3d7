#include "simulation/road_geometry.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/angles.h"
#include "common/error.h"

namespace wheelslam::simulation {
namespace {
// A corner must keep the outer lane edge this far inside its arc (a fillet of radius r offset
// by more than r would fold over). Real recorded routes (KML) turn on the spot at their ends:
// the robot route has U-turns of 0.6 m radius, so the margin is small.
constexpr double kMinCornerMargin = 0.1;
}  // namespace

RoadGeometry::RoadGeometry(const RoadOptions& road)
    : closed_(road.closed), lanes_(road.lanes), lane_width_(road.lane_width_m) {
  const std::vector<Eigen::Vector2d>& p = road.points;
  const int n = static_cast<int>(p.size());
  const int segments = closed_ ? n : n - 1;
  std::vector<double> seg_heading(segments), seg_length(segments);
  for (int j = 0; j < segments; ++j) {
    const Eigen::Vector2d d = p[(j + 1) % n] - p[j];
    seg_heading[j] = std::atan2(d.y(), d.x());
    seg_length[j] = d.norm();
  }
  // Corner v joins segment v-1 and segment v. Open roads have corners 1..n-2, closed ones 0..n-1.
  // Each corner may use half of each adjacent segment (all of it towards an open road's end).
  std::vector<double> turn(n, 0.0), tangent(n, 0.0), radius(n, 0.0);
  auto has_corner = [&](int v) { return closed_ || (v > 0 && v < n - 1); };
  const double outer_lane = std::abs(LaneCentre(0)) + 0.5 * lane_width_;
  for (int v = 0; v < n; ++v) {
    if (!has_corner(v)) continue;
    const int in = (v - 1 + segments) % segments, out = v % segments;
    turn[v] = common::WrapAngle(seg_heading[out] - seg_heading[in]);
    if (std::abs(turn[v]) < 1e-9) continue;
    const double half_tan = std::tan(0.5 * std::abs(turn[v]));
    const double avail_in = seg_length[in] * (has_corner((v - 1 + n) % n) ? 0.5 : 1.0);
    const double avail_out = seg_length[out] * (has_corner((v + 1) % n) ? 0.5 : 1.0);
    const double wanted =
        v < static_cast<int>(road.point_radii.size()) && !std::isnan(road.point_radii[v])
            ? road.point_radii[v]
            : road.corner_radius_m;
    radius[v] = std::min(wanted, std::min(avail_in, avail_out) / half_tan);
    tangent[v] = radius[v] * half_tan;
    if (radius[v] < outer_lane + kMinCornerMargin) {
      std::ostringstream msg;
      msg.precision(4);
      msg << "key network.roads." << road.name << ".corner_radius_m: the corner at point " << v
          << " (turning " << std::abs(common::RadToDeg(turn[v])) << " deg) gets radius "
          << radius[v] << " m, less than the outer lane edge (" << outer_lane
          << " m from the centre line) plus " << kMinCornerMargin << " m; make the segments longer or the turn gentler";
      throw common::ConfigError(msg.str());
    }
  }
  auto add_line = [&](const Eigen::Vector2d& a, double heading, double len) {
    if (len <= 1e-12) return;
    pieces_.push_back({a, heading, 0.0, length_, len});
    length_ += len;
  };
  auto add_arc = [&](int v, const Eigen::Vector2d& a, double heading_in) {
    if (tangent[v] <= 0.0) return;
    const double kappa = (turn[v] > 0 ? 1.0 : -1.0) / radius[v];
    const double len = radius[v] * std::abs(turn[v]);
    pieces_.push_back({a, heading_in, kappa, length_, len});
    length_ += len;
  };
  for (int j = 0; j < segments; ++j) {
    const int v0 = j, v1 = (j + 1) % n;
    const double t0 = has_corner(v0) ? tangent[v0] : 0.0;
    const double t1 = has_corner(v1) ? tangent[v1] : 0.0;
    const Eigen::Vector2d dir = Forward(seg_heading[j]);
    add_line(p[v0] + t0 * dir, seg_heading[j], seg_length[j] - t0 - t1);
    if (has_corner(v1)) add_arc(v1, p[v1] - t1 * dir, seg_heading[j]);
  }
  // Continuous headings along the road (arcs add their turn; lines restart from atan2).
  for (size_t i = 1; i < pieces_.size(); ++i) {
    const Piece& prev = pieces_[i - 1];
    const double end_heading = prev.heading + prev.curvature * prev.length;
    pieces_[i].heading = end_heading + common::WrapAngle(pieces_[i].heading - end_heading);
  }
}

double RoadGeometry::WrapStation(double station) const {
  if (!closed_) return std::clamp(station, 0.0, length_);
  double s = std::fmod(station, length_);
  if (s < 0.0) s += length_;
  return s;
}

CentreLinePoint RoadGeometry::At(double station) const {
  const double s = WrapStation(station);
  auto it =
      std::upper_bound(pieces_.begin(), pieces_.end(), s,
                       [](double value, const Piece& piece) { return value < piece.station; });
  const Piece& piece = it == pieces_.begin() ? pieces_.front() : *(it - 1);
  const double u = std::min(s - piece.station, piece.length);
  CentreLinePoint out;
  out.curvature = piece.curvature;
  if (piece.curvature == 0.0) {
    out.heading = piece.heading;
    out.position = piece.start + u * Forward(piece.heading);
  } else {
    const double k = piece.curvature;
    out.heading = piece.heading + k * u;
    out.position = piece.start + Eigen::Vector2d(std::sin(out.heading) - std::sin(piece.heading),
                                                 std::cos(piece.heading) - std::cos(out.heading)) /
                                     k;
  }
  return out;
}

}  // namespace wheelslam::simulation
