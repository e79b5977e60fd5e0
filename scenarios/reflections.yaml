# Library: ghost reflections: four shiny spots on a table at the volume's edge, seen by every
# camera (consistent in 3D, unlike random ghost blobs). Observed analytically.
# Keys: scenarios/README.md.
name: reflections
seed: 16
rig: {cameras: 6, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
props:
  - {name: table, shape: box, position_m: [1.2, 0.0, 0.37], size_m: [0.4, 0.3, 0.37]}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
stressors:
  reflections: [[1.0, -0.2, 0.75], [1.4, 0.2, 0.75], [1.1, 0.25, 0.75], [1.35, -0.25, 0.75]]
thresholds: {labeling.accuracy_min: 0.999, labeling.swaps_max: 0, marker3d.recall_min: 0.99,
             joints.rmse_deg_mean_max: 2.0}
