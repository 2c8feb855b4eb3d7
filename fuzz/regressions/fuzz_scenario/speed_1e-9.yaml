network:
  roads:
    r:
      points: [[0, 0], [100, 0]]
plan:
  legs: ["r forward"]
vehicle:
  speed_mps: 1e-9
