# The demo scenario of the README: three laps of parallel_roads (about 2.1 km, seconds end to end).
simulation:
  name: default
  description: "three laps of the Seq. 1-like parallel roads"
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
  laps: 3
  legs: ["avenue forward", "avenue reverse"]
vehicle:
  speed_mps: 6.6
  min_turn_radius_m: 2.5
