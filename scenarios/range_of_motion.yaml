# A range-of-motion trial after the start pose: each leg in turn circles at the hip while the
# arms circle, so the subject's hip and shoulder centres are found functionally
# (ik.range_of_motion_s) instead of from the markers around them.
# Keys: scenarios/README.md.
name: range_of_motion
seed: 4
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.80, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0.3, -0.2], heading_deg: 60}
motion:
  - {type: range_of_motion, duration_s: 4.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
ik: {tpose_s: 0.75, range_of_motion_s: 4.0}
thresholds: {}
