# parallel_roads with a Wheel-INS that is already good (DR RMSE about 2 m over 5.7 km): the
# regime where a back-end earns its keep only if it never bends the truth.
simulation:
  name: parallel_lowdrift
  description: "Seq. 1-like parallel roads, 8 laps, low-drift Wheel-INS"
  seed: 1
network:
  roads:
    avenue:
      points: [[-65, -78], [-10, -10], [60, 13], [150, 40], [200, 72], [222, 95]]
      corner_radius_m: 150
      lanes: 2
      lane_width_m: 7.0
      crown_offset_m: 0.0
      crown_roll_deg: -1.6
plan:
  laps: 8
  legs: ["avenue forward", "avenue reverse"]
vehicle:
  speed_mps: 6.6
  min_turn_radius_m: 2.5
errors:
  heading_drift_deg_per_100m: -0.03
  heading_bias_std_deg_per_100m: 0.06
  distance_scale_std: 0.002
