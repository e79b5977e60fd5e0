# Two dancers of 1.6 and 1.9 m in one volume: each labeled from the start pose at its own mark,
# they walk past each other 1.4 m apart (each hiding the other's markers from some cameras),
# turn, and reach across themselves. Eight cameras on the paper's ring; labels S1:MARKER and
# S2:MARKER in every output, metrics per subject under `subjects`.
# Keys: scenarios/README.md (subjects).
name: two_subjects
seed: 3
rig: {cameras: 8, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {models_dir: ../models, marker_set: ../models/markers.yaml}
subjects:
  - name: S1
    height_m: 1.60
    start_xy_m: [-0.9, -0.7]
    heading_deg: 0
    motion:
      - {type: walk_line, duration_s: 2.0, speed: 0.7}
      - {type: turn, duration_s: 1.5}
      - {type: reach_across, duration_s: 1.5}
  - name: S2
    height_m: 1.90
    start_xy_m: [0.9, 0.7]
    heading_deg: 180
    motion:
      - {type: walk_line, duration_s: 2.0, speed: 0.7}
      - {type: turn, duration_s: 1.5}
      - {type: reach_across, duration_s: 1.5}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds:
  labeling.cross_subject_swaps_max: 0
  labeling.swaps_max: 0
  marker3d.recall_min: 0.999
  subjects.S1.labeling.accuracy_min: 0.999
  subjects.S1.labeling.swaps_max: 0
  subjects.S1.joints.rmse_deg_mean_max: 1.0
  subjects.S2.labeling.accuracy_min: 0.999
  subjects.S2.labeling.swaps_max: 0
  subjects.S2.joints.rmse_deg_mean_max: 1.0
