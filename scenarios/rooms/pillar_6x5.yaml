# studio_6x5 with a column 0.8 m across, floor to ceiling, standing on the capture volume's east
# edge: its shadow hides the volume behind it from the cameras beyond it. Planned for six
# cameras (`mocap plan ... --cameras 6`): the six-camera ring leaves points in that shadow
# under three views. Keys: plan/README.md.
name: pillar_6x5
room: {size_m: [6, 5, 3]}
mounts:
  - {type: walls, height_m: [1.0, 2.9]}
obstacles:
  - {name: pillar, shape: cylinder, position_m: [1.5, 1.0, 1.5], size_m: [0.4, 1.5]}
volume: {shape: box, centre_m: [0, 0, 1.0], size_m: [3, 3, 2]}
marker_diameter_m: 0.025
subject_heights_m: [1.5, 1.9]
fps: 200
lenses:
  - {name: 1280_3.5mm, width: 1280, height: 1024, focal_mm: 3.5, pixel_um: 4.8}
  - {name: 1280_4.5mm, width: 1280, height: 1024, focal_mm: 4.5, pixel_um: 4.8}
  - {name: 1280_6mm, width: 1280, height: 1024, focal_mm: 6.0, pixel_um: 4.8}
