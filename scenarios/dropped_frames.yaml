# Library: frame sets lost on the way to the server: 1% of sets start a run of 3 lost ones
# (a busy camera computer, a congested switch). The tracker is told nothing but the frame ids.
# Observed analytically. Keys: scenarios/README.md.
name: dropped_frames
seed: 21
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
stressors:
  dropped_frames: 0.01
  dropped_frame_burst: 3
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.rmse_mm_max: 1.0,
             marker3d.recall_min: 0.995, joints.rmse_deg_mean_max: 2.0}
