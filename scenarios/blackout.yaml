# Total blackouts: every camera sees nothing for 1.2 s (mid-walk, labels dropped), and later for
# 0.8 s (too short to drop them, too long for the markers to be where they were). The subject
# is labeled again in whatever pose it is in, from its geometry learned while it was tracked.
# Keys: scenarios/README.md.
name: blackout
seed: 4
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.0}
  - {type: arm_circles, duration_s: 1.5, speed: 1.0}
  - {type: walk, duration_s: 2.0, speed: 1.0, seed: 7}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
stressors:
  blackouts:
    - {start_s: 2.6, duration_s: 1.2}
    - {start_s: 5.2, duration_s: 0.8}
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0}
