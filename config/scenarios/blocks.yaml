# An irregular block circuit (Seq. 2/3-like): a closed one-way loop of ~1.1 km with nine corners
# of different radii and lengths, driven 4 times; Wheel-INS drifts as in `circuit`.
simulation:
  name: blocks
  description: "irregular block circuit of ~1.1 km, 9 corners, 4 laps"
  seed: 1
network:
  roads:
    blocks:
      points: [[0, 0], [0, 160, 15], [70, 175, 25], [85, 260, 12], [210, 250, 30],
               [230, 120, 18], [150, 95, 10], [160, 20, 22], [90, -15, 35]]
      closed: true
      lanes: 1
      one_way: true
      crown_offset_m: -5.0
terrain:
  superelevation_max_deg: 1.0
plan:
  laps: 4
  legs: ["blocks forward"]
vehicle:
  speed_mps: 6.0
  stops_per_km: 0.3
errors:
  heading_drift_deg_per_100m: -0.35
