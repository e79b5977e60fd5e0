# Library: arms crossing the body (reach across, then arm circles), observed analytically.
# Keys: scenarios/README.md.
name: arms_crossing
seed: 11
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: reach_across, duration_s: 1.5, speed: 1.0}
  - {type: arm_circles, duration_s: 1.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.recall_min: 0.99,
             joints.rmse_deg_mean_max: 2.0}
