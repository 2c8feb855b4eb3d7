# The real route of the Wheel-INS robot experiment, driven once as recorded: the GINS ground
# truth ../shared/data/routes/wheel-ins_robot_GINS.kml (read in place; `simulate` stops with one
# line naming the file where ../shared is absent), a Pioneer 3DX on a T-shaped route driven about
# 5 times (1.28 km) at 1.4 m/s. A low-drift Wheel-INS (DR RMSE about 1.3 m): the regime where a
# back-end must not make things worse. The route is one long road, so the surface comes from
# the world field (consistent wherever the route passes again), not from per-road profiles.
simulation:
  name: robot_route
  description: "real Wheel-INS robot route (KML) driven once as recorded, 1.4 m/s, low drift"
  seed: 1
network:
  roads:
    route:
      kml: ../../../shared/data/routes/wheel-ins_robot_GINS.kml
      kml_spacing_m: 1.0
      corner_radius_m: 2.0
      lanes: 1
      lane_width_m: 0.4
      one_way: true
      crown_offset_m: -100.0     # a single cross-fall (no crown under the wheel)
      crown_roll_deg: -1.0
terrain:
  crossfall_std_deg: 0.0       # per-road profiles would not repeat where the route comes back
  lane_std_deg: 0.0
  bank_std_deg: 0.5
  bank_correlation_m: 15
  superelevation_deg: 0.0
plan:
  laps: 1
  legs: ["route forward"]
  lane_offset_std_m: 0.05
  lane_wander_std_m: 0.05
  lane_wander_correlation_m: 20
  lane_change_length_m: 5.0
vehicle:
  speed_mps: 1.4
  speed_variation: 0.05
  max_lateral_accel_mps2: 0.5
  max_accel_mps2: 0.5
  max_decel_mps2: 0.5
  min_turn_radius_m: 0.2
  wheel_radius_m: 0.097
errors:
  heading_drift_deg_per_100m: -0.2
  heading_bias_std_deg_per_100m: 0.3
  heading_bias_correlation_m: 100
# The route on the earth: the KML's first point is the start, so ground_truth.kml /
# .geojson lie on the recorded route (local north is true north, as in the KML import).
origin:
  latitude_deg: 30.550732877
  longitude_deg: 114.377918386
