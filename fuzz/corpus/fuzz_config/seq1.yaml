# The reference parameters for the paper's Seq. 1 (Wu et al., RA-L 2022, Table II and the
# reference implementation's config) on the real Wheel-INS file, read in place from ../shared.
input:
  path: ../../shared/data/wheelslam-seq1/wheel-ins_DR.bin
  data_fraction: 0.5            # the paper's Seq. 1 is the first half of the shipped file
  max_rows: 0                   # 0: no limit
  initial_heading_deg: 27.58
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
backend:
  enabled: true
