# A 6 m x 5 m room, 3 m high, with a 3 x 3 x 2 m capture volume in its middle: cameras on the
# walls between 1.0 m and 2.9 m. A 1280 x 1024 camera (4.8 um pixels) with three lenses on offer.
# Keys: plan/README.md.
name: studio_6x5
room: {size_m: [6, 5, 3]}
mounts:
  - {type: walls, height_m: [1.0, 2.9]}
volume: {shape: box, centre_m: [0, 0, 1.0], size_m: [3, 3, 2]}
marker_diameter_m: 0.025
subject_heights_m: [1.5, 1.9]
fps: 200
lenses:
  - {name: 1280_3.5mm, width: 1280, height: 1024, focal_mm: 3.5, pixel_um: 4.8}
  - {name: 1280_4.5mm, width: 1280, height: 1024, focal_mm: 4.5, pixel_um: 4.8}
  - {name: 1280_6mm, width: 1280, height: 1024, focal_mm: 6.0, pixel_um: 4.8}
