# Self-occlusion: from the start pose, reach across the body, crouch, turn about, and walk:
# markers go out of sight of some cameras (labels must hold) and, in the walk, of all of them
# (they are filled).
# Keys: scenarios/README.md.
name: occlusion
seed: 3
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: reach_across, duration_s: 1.2, speed: 1.0}
  - {type: crouch, duration_s: 1.2, speed: 1.0}
  - {type: turn, duration_s: 1.2, speed: 1.0}
  - {type: walk, duration_s: 6.0, speed: 1.2, seed: 5}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0}
