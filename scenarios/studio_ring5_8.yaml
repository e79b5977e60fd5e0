# Library: the default walk in a wider studio than the paper's: eight 640 x 480 cameras
# (f = 900 px, 240 fps) on a 5 m ring at 2.6 m with real lens and aim spreads, calibrated by the
# run's own wand session (its L-frame is seen the other way round by some cameras: mended,
# recon/lframe_fit.h). Observed analytically. Keys: scenarios/README.md.
name: studio_ring5_8
seed: 7
rig: {cameras: 8, radius_m: 5.0, height_m: 2.6, focal_px: 900, width: 640, height: 480, fps: 240,
      k1_per_px2: 3.9e-8, focal_spread: 0.01, principal_spread_px: 3.0, k1_spread: 0.1,
      aim_spread_m: 0.1}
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
