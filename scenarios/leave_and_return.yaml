# The subject walks straight out of the volume, past the camera ring and through a wall (as
# through a door: props occlude but do not collide), where no camera sees it for 4.4 s (the
# labels are dropped), turns about and walks back in: it is labeled again as it comes back
# into view, a part at a time, in whatever pose it is in. Observed analytically.
# Keys: scenarios/README.md.
name: leave_and_return
seed: 21
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: walk_line, duration_s: 4.5, speed: 1.5}
  - {type: turn, duration_s: 2.0, speed: 1.0}
  - {type: walk_line, duration_s: 4.5, speed: 1.5}
  - {type: walk, duration_s: 1.5, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
props:
  - {name: wall, shape: box, position_m: [4.7, 0, 1.6], size_m: [0.05, 4.5, 1.6]}
observation: {path: analytic}
# Scored by scenarios/reconstruction_accuracy_test (LabelsComeBackAfterTheSubjectLeavesAndReturns)
# inside the volume only: outside it the far cameras see the feet too small for the nominal
# accuracy.
thresholds: {}
