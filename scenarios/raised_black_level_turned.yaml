# Library: raised_black_level.yaml's sensor, the subject facing 250 deg and walking at 1.4 m/s
# (356 swaps with the default sensor's fixed thresholds). Rendered. Keys: scenarios/README.md.
name: raised_black_level_turned
seed: 31
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 250}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.4}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 3.0, shot_noise_dn2_per_dn: 0.05, black_level_dn: 10}
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.recall_min: 0.995,
             marker3d.ghosts_per_frame_max: 0.01, centroid.rmse_px_max: 0.05, joints.rmse_deg_mean_max: 1.0}
