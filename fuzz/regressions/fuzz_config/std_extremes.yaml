backend:
  constraint:
    along_track_std_m: 1e-200
  odometry:
    lateral_std_m: 1e200
