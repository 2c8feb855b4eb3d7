# Like the paper's Seq. 1 (the real file ../shared/data/wheelslam-seq1): back and forth on two
# parallel carriageways 7 m apart with a U-turn at each end, legs of ~347 m, 8 laps of ~717 m,
# mean speed ~5.9 m/s. Keys and defaults: simulation/README.md.
simulation:
  name: parallel_roads
  description: "Seq. 1-like: two parallel roads 7 m apart, U-turns at both ends, 8 laps"
  seed: 1
network:
  roads:
    avenue:                      # a divided road: the two carriageways are its two lanes
      points: [[-65, -78], [-10, -10], [60, 13], [150, 40], [200, 72], [222, 95]]
      corner_radius_m: 150
      lanes: 2
      lane_width_m: 7.0
      crown_offset_m: 0.0        # each carriageway falls away from the median: -1.6 deg both ways
      crown_roll_deg: -1.6
plan:
  laps: 8
  legs: ["avenue forward", "avenue reverse"]
vehicle:
  speed_mps: 6.6
  min_turn_radius_m: 2.5
