# Like the paper's Seq. 2 and 3: a closed circuit of ~0.9 km driven 4 times in one direction
# (3.6 km), two lanes with occasional lane changes, a heading drift larger than Seq. 1's (the
# paper's Wheel-INS heading RMSE was 11.4 deg on Seq. 2). Keys and defaults: simulation/README.md.
simulation:
  name: circuit
  description: "Seq. 2/3-like: a 0.9 km two-lane one-way circuit, 4 laps, occasional lane changes"
  seed: 1
network:
  roads:
    ring:
      points: [[0, 0], [220, 30], [280, 210], [130, 290], [-20, 180]]
      closed: true
      corner_radius_m: 45
      lanes: 2
      one_way: true
      crown_offset_m: -5.0       # single cross-fall: both lanes fall away to the right
terrain:
  superelevation_max_deg: 1.0  # campus corners are banked less than open-road curves
plan:
  laps: 4
  legs: ["ring forward"]
  lane_changes_per_km: 0.8
vehicle:
  speed_mps: 6.4
  stops_per_km: 0.3
  stop_min_s: 5
  stop_max_s: 25
errors:
  heading_drift_deg_per_100m: -0.35
