# Like the paper's Seq. 4 and 5: a campus network with two loops that share a central road (the
# spine, driven northwards in one loop and southwards in the other), a turnaround loop south of
# the main junction, two laps of ~4 km (8 km). Revisits in the same direction come one lap
# (~4 km) later, so the heading drift is set lower than Seq. 1's (the paper's Wheel-INS heading
# RMSE was 6.1 and 4.3 deg on Seq. 4 and 5). Keys and defaults: simulation/README.md.
simulation:
  name: campus
  description: "Seq. 4/5-like: two loops sharing a road driven both ways, 2 laps of ~4 km"
  seed: 1
network:
  road_defaults:
    corner_radius_m: 40
    lanes: 2
  roads:
    spine:
      points: [[0, 0], [250, 15], [500, 0]]
      corner_radius_m: 300
    east:
      points: [[500, 0], [530, 200], [470, 450], [250, 530], [50, 430], [0, 0]]
    west:
      points: [[0, 0], [-30, -230], [80, -470], [300, -500], [480, -260], [500, 0]]
    south_loop:
      points: [[0, 0], [-100, 35], [-180, 0], [-100, -35], [0, 0]]
      corner_radius_m: 25
terrain:
  superelevation_max_deg: 2.0
plan:
  laps: 2
  legs: ["spine forward", "east forward", "west forward", "spine reverse", "south_loop forward"]
  junction_radius_m: 10
  lane_changes_per_km: 0.2
vehicle:
  speed_mps: 6.0
  stops_per_km: 0.5
  stop_min_s: 5
  stop_max_s: 30
errors:
  heading_drift_deg_per_100m: -0.10
  heading_bias_std_deg_per_100m: 0.08
  heading_bias_correlation_m: 600
