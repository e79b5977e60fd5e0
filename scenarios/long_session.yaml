# Library: a long session, 20436 frames (78 s): back and forth across the volume, turning
# about at each end, observed analytically. Memory must stay flat (library_test measures it).
# Keys: scenarios/README.md.
name: long_session
seed: 19
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [-0.75, 0], heading_deg: 0}
motion:
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 100}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 200}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 101}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 201}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 102}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 202}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 103}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 203}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 104}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 204}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 105}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 205}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 106}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 206}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 107}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 207}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 108}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 208}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 109}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 209}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 110}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 210}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 111}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 211}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 112}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 212}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 113}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 213}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 114}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 214}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 115}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 215}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 116}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 216}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 117}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 217}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 118}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 218}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 119}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 219}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 120}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 220}
  - {type: walk, duration_s: 1.5, speed: 1.0, seed: 121}
  - {type: turn, duration_s: 2.0, speed: 1.0, seed: 221}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
calibration: {source: truth}
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.recall_min: 0.99,
             joints.rmse_deg_mean_max: 2.0}
