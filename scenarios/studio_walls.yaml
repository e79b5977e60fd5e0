# Library: a studio that is not a ring. A 7 m x 6 m room: four 1024 x 768 cameras with wide
# OpenCV (Brown-Conrady) lenses high in the corners, two 640 x 480 cameras low on the south wall
# and two 800 x 600 cameras at mid height on the east wall, each aimed its own way; lens and aim
# spread as real ones are. Calibrated by the run's own wand session; the default walk.
# Observed analytically. Keys: scenarios/README.md.
name: studio_walls
seed: 5
rig:
  fps: 200
  focal_spread: 0.01
  principal_spread_px: 3.0
  k1_spread: 0.1
  aim_spread_m: 0.05
  camera_list:
    - {name: corner_ne, position_m: [3.4, 2.9, 2.8], look_at_m: [0, 0, 0.9], width: 1024, height: 768,
       focal_px: 800, model: brown_conrady, distortion: [-0.12, 0.05, 0.001, -0.0007, 0.01]}
    - {name: corner_nw, position_m: [-3.4, 2.9, 2.8], look_at_m: [0, 0, 0.9], width: 1024, height: 768,
       focal_px: 800, model: brown_conrady, distortion: [-0.12, 0.05, 0.0, 0.001, 0.01]}
    - {name: corner_sw, position_m: [-3.4, -2.9, 2.8], look_at_m: [0, 0, 0.9], width: 1024, height: 768,
       focal_px: 800, model: brown_conrady, distortion: [-0.11, 0.04, -0.001, 0.0, 0.0]}
    - {name: corner_se, position_m: [3.4, -2.9, 2.8], look_at_m: [0, 0, 0.9], width: 1024, height: 768,
       focal_px: 800, model: brown_conrady, distortion: [-0.12, 0.05, 0.0, 0.0, 0.01]}
    - {name: south_w, position_m: [-1.2, -2.9, 1.2], look_at_m: [-0.3, 0, 1.0], width: 640, height: 480,
       focal_px: 520, model: pixel_radial, distortion: [3.9e-8]}
    - {name: south_e, position_m: [1.2, -2.9, 1.2], look_at_m: [0.3, 0, 1.0], width: 640, height: 480,
       focal_px: 520, model: pixel_radial, distortion: [3.9e-8]}
    - {name: east_n, position_m: [3.4, 1.0, 2.2], look_at_m: [0, 0.3, 0.8], width: 800, height: 600,
       focal_px: 650}
    - {name: east_s, position_m: [3.4, -1.0, 2.2], look_at_m: [0, -0.3, 0.8], width: 800, height: 600,
       focal_px: 650}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds: {calibration.center_error_mm_max_max: 2.0, calibration.rotation_error_deg_max_max: 0.05,
             labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.recall_min: 0.995,
             joints.rmse_deg_mean_max: 1.0}
