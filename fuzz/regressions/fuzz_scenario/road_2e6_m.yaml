network:
  roads:
    r:
      points: [[-1e6, 0], [1e6, 0]]
plan:
  laps: 1000
  legs: ["r forward"]
