# Defaults for any DR file (pass it with --input): the reference front-end parameters, the whole
# file, the initial heading from row 0 of the file (Wheel-INS and `wheelslam simulate` put the
# absolute heading there).
input:
  path: ""
  data_fraction: 1.0
  max_rows: 0                   # 0: no limit
  initial_heading_deg: file
frontend:
  seed: 1
  particles: 100
  threads: 0                    # 0: one per core (at most 4); results do not depend on it
  resample_neff_ratio: 0.5
  reset_weights_after_resampling: false
  weight_update: reference
  motion:
    distance_std_ratio: 0.05
    heading_increment_std_deg: 0.05
  map:
    cell_size_m: 1.5
  loop:
    sequence_length: 100
    window: 5
    correlation_threshold: 0.4
    min_count_above: 2
    revisit_min_interval_s: 30.0
    max_heading_difference_deg: 30.0
  random:
    replay_normals: ""
    replay_uniforms: ""
backend:
  enabled: true

--set
frontend.particles=5
backend.robust.scale=2.5
frontend.loop={window: 7}
