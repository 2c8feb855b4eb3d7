# wheelslam run: every key of the run config with its default, unit and meaning (the values are
# the reference front-end's Seq. 1 parameters and the back-end's defaults; a test checks that
# this file lists every key `wheelslam run` reads). Pass the DR file with --input; the initial
# heading comes from row 0 of the file (Wheel-INS and `wheelslam simulate` put the absolute
# heading there). Angles people type are in degrees (_deg), everything in files is SI.
input:
  path: ""                      # DR file, relative to this file; --input overrides
  data_fraction: 1.0            # process the first floor(rows x fraction) rows, (0, 1]
  max_rows: 0                   # then at most this many rows [rows]; 0: no limit
  columns: ""                   # a text DR file's column names in order (e.g. time,distance,dphi,roll); "": its header line
  spacing: check                # rows must be 0.5 m of travel apart (check), or resample them to 0.5 m (resample)
  initial_heading_deg: file     # initial heading [deg, from north towards east], or file: row 0's heading column
  # origin:                     # optional: where the local frame sits on the earth (KML/GeoJSON outputs when set)
  #   latitude_deg: 30.528      # WGS-84 latitude of the start [deg], [-90, 90]; required with origin
  #   longitude_deg: 114.357    # WGS-84 longitude of the start [deg], [-180, 180]; required with origin
  #   height_m: 0.0             # ellipsoidal height of the start [m], [-1000, 10000]
  #   heading_deg: 0.0          # direction of the local north axis, clockwise from true north [deg]
  prior_maps: []                # earlier runs' output folders: their terrain map is every particle's from the start (--prior-map)
  joint_prior_maps: false       # with prior_maps: smooth the maps' drives with this one, the new map to joint_map/1, 2, ... (--joint)
  # initial_pose:               # optional: the start in the prior map's frame and how well it is known (the heading: initial_heading_deg)
  #   north_m: 0.0              # [m]
  #   east_m: 0.0               # [m]
  #   north_std_m: 0.0          # each particle draws its own start about it [m], >= 0
  #   east_std_m: 0.0           # [m], >= 0
  #   heading_std_deg: 0.0      # [deg], >= 0
frontend:
  seed: 1                       # seed of the filter's random draws (the simulator has its own), >= 0
  particles: 100                # particles N, >= 1
  threads: 0                    # threads of the particle loop; 0: one per core (at most 4); results do not depend on it
  resample_neff_ratio: 0.5      # resample when Neff < ratio x N, (0, 1] (Algorithm 1 says 0.75)
  reset_weights_after_resampling: false  # true: weights 1/N after resampling (the reference keeps them)
  weight_update: reference      # reference: w *= exp(rms(V) n_above / W); paper: eq. (7)
  motion:
    distance_std_ratio: 0.05    # distance noise std as a fraction of the row's distance [-]
    heading_increment_std_deg: 0.05  # heading-increment noise std per row [deg]
  map:
    cell_size_m: 1.5            # terrain map cell size [m]
  loop:
    sequence_length: 100        # roll samples compared per correlation [rows] (50 m)
    window: 5                   # correlation window W (N_r) [evaluations]
    correlation_threshold: 0.4  # C_thr, Pearson correlation [-1, 1]
    min_count_above: 2          # accepted when more than this many window values exceed C_thr
    revisit_min_interval_s: 30.0     # a cell is a revisit only this long after its last visit [s]
    max_heading_difference_deg: 30.0 # heading gate against the cell's entry heading [deg]
  random:
    replay_normals: ""          # the reference's normal draws from a file (exact comparisons; with replay_uniforms)
    replay_uniforms: ""         # the reference's uniform draws from a file (with replay_normals)
backend:
  enabled: true                 # run the pose-graph back-end (trajectory_smoothed.tum, smoothed_ columns)
  keyframe_spacing_rows: 80     # rows between graph nodes in the re-solves [rows], >= 1
  final_keyframe_spacing_rows: 20  # rows between graph nodes in the final solve [rows], >= 1
  solve_every_update: true      # re-solve after every row that changes the closures; false: only at the end
  check_final_batch: false      # also solve the final constraint set from scratch and report the distance (summary.json backend.batch_check_max_m)
  compute_covariance: false     # per-pose marginal covariance after the final solve (covariance_smoothed.csv)
  odometry:
    distance_std_ratio: frontend  # odometry distance std per row as ratio x d [-]; frontend: frontend.motion's
    heading_increment_std_deg: frontend  # odometry heading std per row [deg]; frontend: frontend.motion's
    heading_drift_std_deg_per_100m: 0.15 # constant heading-rate bias state, prior std [deg/100 m]; 0: off
    distance_scale_std: 0.005            # distance scale error state, prior std [-], [0, 0.5]; 0: off
    heading_noise_from_revisits: true    # final solve: heading noise tightened to the revisits' variance factor
  revisit:
    cross_track_std_m: 0.4      # cross-track std between two passes [m]
    heading_std_deg: 0.3        # heading std between two passes [deg]
    lane_width_m: 3.5           # lane hypotheses of the final solve: a revisit may be +- this aside [m]; 0: off
    lane_change_probability: 0.1  # prior probability of a revisit in another lane [-], (0, 1)
    min_roll_correlation: 0.5   # below: the revisit is inconsistent [-1, 1]
  robust:
    loss: dcs                   # loss on loop constraints: none, huber, cauchy, dcs
    scale: 7.81                 # DCS Phi (on r^T r); Huber/Cauchy a (on |r|)
    reject_outliers: true       # chi-square gate after the robust solve
    rejection_chi2: 16.27       # the gate on r^T r (99.9 %, 3 dof)
  solver:
    max_iterations: 100         # Levenberg-Marquardt iterations of the final solve
    num_threads: 1              # Jacobian evaluation threads, >= 1
  incremental:
    window_nodes: 20            # re-solves during the run free the newest this many keyframe nodes; 0: all
