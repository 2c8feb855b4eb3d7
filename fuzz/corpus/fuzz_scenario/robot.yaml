# Like the Wheel-INS robot experiment (../shared/data/routes/wheel-ins_robot_GINS.kml, a Pioneer
# 3DX): a T-shaped route of ~260 m driven 5 times (1.3 km) at 1.4 m/s, wheel radius 0.097 m. The
# robot keeps to the right of the 2.4 m wide crowned paths, makes U-turns of 0.6 m radius at the
# ends and rounds the junction. Keys and defaults: simulation/README.md.
simulation:
  name: robot
  description: "Wheel-INS robot-like: T-shaped route driven 5 times, 1.4 m/s"
  seed: 1
network:
  road_defaults:
    lanes: 2
    lane_width_m: 1.2
    crown_offset_m: 0.0          # crowned paths: both directions read the cross-fall alike
    crown_roll_deg: -1.0
    crown_width_m: 0.3
  roads:
    stem:
      points: [[0, 0], [55, 0]]
    bar:
      points: [[55, -37.5], [55, 37.5]]
terrain:
  superelevation_deg: 0.0
plan:
  laps: 5
  legs: ["stem forward", "bar reverse from=37.5", "bar forward", "bar reverse to=37.5",
         "stem reverse"]
  junction_radius_m: 1.5
  lane_offset_std_m: 0.1
  lane_wander_std_m: 0.05
  lane_change_length_m: 5.0
vehicle:
  speed_mps: 1.4
  speed_variation: 0.05
  max_lateral_accel_mps2: 0.5
  max_accel_mps2: 0.5
  max_decel_mps2: 0.5
  min_turn_radius_m: 0.4
  wheel_radius_m: 0.097
errors:
  heading_drift_deg_per_100m: -0.9
  heading_bias_std_deg_per_100m: 1.2
  heading_bias_correlation_m: 100
