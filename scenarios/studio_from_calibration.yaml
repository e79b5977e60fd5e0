# Library: a studio filmed through a calibration file's cameras (rig.calibration_file): a real
# rig's calibration of `mocap calibrate` stands for the twin's cameras exactly, and the run's own
# wand session calibrates them again from it. Here the file is studio_walls.yaml's calibrated
# rig (rigs/walls_calibrated.yaml). The default walk, facing 200 deg. (Facing 120 or 300 deg,
# the right wrist's marker is seen whole and unmerged by one camera only in the start pose: the
# subject cannot be measured, and the run says so and exits 3.) Observed analytically.
# Keys: scenarios/README.md.
name: studio_from_calibration
seed: 9
rig: {calibration_file: rigs/walls_calibrated.yaml}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0.3, -0.2], heading_deg: 200}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds: {calibration.center_error_mm_max_max: 2.0, calibration.rotation_error_deg_max_max: 0.05,
             labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.recall_min: 0.995,
             joints.rmse_deg_mean_max: 1.0}
