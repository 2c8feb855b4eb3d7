# The real route of the Wheel-INS car experiment, driven once as recorded: the GINS ground truth
# ../shared/data/routes/wheel-ins_car_GINS.kml (read in place; `simulate` stops with one line
# naming the file where ../shared is absent), an SUV driven twice around the Wuhan University
# campus (12.2 km) at about 4.7 m/s (the paper's Seq. 4/5 roads). The route is one long road, so
# the surface comes from the world field (consistent wherever the route passes again).
simulation:
  name: car_route
  description: "real Wheel-INS car route (KML) driven once as recorded, 12.2 km, 4.7 m/s"
  seed: 1
network:
  roads:
    route:
      kml: ../../../shared/data/routes/wheel-ins_car_GINS.kml
      kml_spacing_m: 4.0
      corner_radius_m: 12.0
      lanes: 1
      lane_width_m: 3.5
      one_way: true
      crown_offset_m: -100.0     # a single cross-fall (no crown under the wheel)
      crown_roll_deg: -1.6
terrain:
  crossfall_std_deg: 0.0       # per-road profiles would not repeat where the route comes back
  lane_std_deg: 0.0
  bank_std_deg: 0.6
  bank_correlation_m: 40
plan:
  laps: 1
  legs: ["route forward"]
vehicle:
  speed_mps: 5.0
  min_turn_radius_m: 2.0
  stops_per_km: 0.3
errors:
  heading_drift_deg_per_100m: -0.10
# The route on the earth: the KML's first point is the start, so ground_truth.kml /
# .geojson lie on the recorded route (local north is true north, as in the KML import).
origin:
  latitude_deg: 30.550794043
  longitude_deg: 114.377949886
