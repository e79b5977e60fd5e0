# Library: camera 1 is knocked 1 deg (panned) at 1.5 s and keeps its old calibration: its rays
# miss by centimetres and must be outvoted. Observed analytically.
# Keys: scenarios/README.md.
name: camera_bump
seed: 15
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
stressors:
  camera_bumps:
    - {camera: 1, start_s: 1.5, angle_deg: 1.0, axis: [0, 1, 0]}
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.rmse_mm_max: 1.0,
             joints.rmse_deg_mean_max: 2.0}
