# Hull meshes in this folder and the parameters they were built from.
# Written by meshes/make_meshes.py; edit and rerun that script rather than this file.
schema_version: 1
units:
  length: m
  volume: m3
body_axes: x forward, y starboard, z down; origin at the volume centroid
target_volume_m3: 0.013613568
meshes:
- file: paper-oval.stl
  shape: oval
  parameters:
    length_m: 0.52
    width_m: 0.25
    height_m: 0.2
  volume_m3: 0.013613568
  mesh_volume_m3: 0.013584152
  faces: 5120
- file: sphere.stl
  shape: sphere
  parameters:
    diameter_m: 0.2962
  volume_m3: 0.013606731
  mesh_volume_m3: 0.013577329
  faces: 5120
- file: cylinder-rounded.stl
  shape: cylinder
  parameters:
    length_m: 0.5
    diameter_m: 0.2
    ends: rounded
  volume_m3: 0.013613568
  mesh_volume_m3: 0.013581641
  faces: 4096
- file: cylinder-flat.stl
  shape: cylinder
  parameters:
    length_m: 0.4333
    diameter_m: 0.2
    ends: flat
  volume_m3: 0.013612521
  mesh_volume_m3: 0.013590665
  faces: 256
- file: saucer.stl
  shape: saucer
  parameters:
    diameter_m: 0.4021
    height_m: 0.1608
  volume_m3: 0.013612968
  mesh_volume_m3: 0.013583552
  faces: 5120
