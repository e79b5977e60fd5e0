# Calibration session in a wider studio than the paper's: eight 640 x 480 cameras (f = 900 px,
# 240 fps) on a 5 m ring at 2.6 m, lenses and aim spread as real ones are. Seen from that low
# and far, the L-frame on the floor is foreshortened so that some cameras see its short arm's
# marker nearer the long arm's far end than its corner (recon/lframe_fit.h mends them).
# Observed analytically. `mocap calibrate scenarios/calibration_ring5_8.yaml --out DIR`.
# Keys: scenarios/README.md.
name: calibration_ring5_8
seed: 7
rig: {cameras: 8, radius_m: 5.0, height_m: 2.6, focal_px: 900, width: 640, height: 480, fps: 240,
      k1_per_px2: 3.9e-8, focal_spread: 0.01, principal_spread_px: 3.0, k1_spread: 0.1,
      aim_spread_m: 0.1}
subject: {kind: calibration_tools, models_dir: ../models, marker_set: ../models/calibration_tools.yaml}
calibration_session: {lframe_s: 0.5, wand_s: 10.0, speed: 1.0}
sim: {mode: kinematic}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds: {}
