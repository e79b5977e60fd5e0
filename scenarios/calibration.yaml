# Calibration session on the twin: the paper's six-camera studio, whose cameras differ from their
# nominal lens (focal length, principal point, distortion) and aim as real ones do. The L-frame
# lies on the floor for 0.5 s, then the wand is waved through the volume for 10 s (2620 frames).
# `mocap calibrate scenarios/calibration.yaml --out DIR` films it, calibrates, and compares with
# the true cameras. Keys: scenarios/README.md.
name: calibration
seed: 7
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8, focal_spread: 0.01, principal_spread_px: 3.0, k1_spread: 0.1,
      aim_spread_m: 0.1}
subject: {kind: calibration_tools, models_dir: ../models, marker_set: ../models/calibration_tools.yaml}
calibration_session: {lframe_s: 0.5, wand_s: 10.0, speed: 1.0}
sim: {mode: kinematic}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
thresholds: {}
