# A layout problem for `auv-studio optimize DESIGN --spec examples/optimize-oval.yaml` (docs/optimize.md).
# Four horizontal thrusters and two verticals in port/starboard pairs on the paper's oval hull, kept clear
# of a camera dome at the nose and a battery hatch on top, for the worst-case capacity over the five DoF a
# hovering survey vehicle needs, with offset and N-1 penalties.
groups:
  - name: H
    count: 4
    symmetric: true
    directions: {kind: cone, axis: [0, 0, 1], angle_deg: 90}
  - name: V
    count: 2
    symmetric: true
    directions: {kind: axes, axes: [[0, 0, 1], [0, 0, -1]]}
offset_m: 0.03
min_spacing_m: 0.12
keep_out:
  - {name: camera dome, shape: sphere, centre_m: [0.26, 0.0, 0.0], radius_m: 0.1}
  - {name: battery hatch, shape: box, min_m: [-0.1, -0.2, -0.2], max_m: [0.1, 0.2, -0.05]}
objective:
  kind: mix
  dofs: [surge, sway, heave, roll, yaw]
  offset_weight: 1.0
  n_minus_one_weight: 0.5
