# A 2.0 m subject starting off-centre, facing right-back; labels must be right from the first
# second. Keys: scenarios/README.md.
name: subject_200
seed: 13
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 2.00, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [-0.5, 0.4], heading_deg: -100}
motion:
  - {type: arm_circles, duration_s: 1.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
thresholds: {labeling.accuracy_min: 0.9995, labeling.swaps_max: 0}
