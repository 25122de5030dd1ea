# paper-saucer-hover — the paper's 8-thruster hovering layout on its 13.6 L saucer (Table 1), twin of paper-oval-hover.
#
# Sources and derivations (see docs/design-schema.md and presets/paper-oval-hover.yaml):
# - Hull: the saucer (oblate spheroid) of the paper's Table 1 at the common 13.6 L: 0.4021 m diameter,
#   0.1608 m high, as in meshes/meshes.yaml (V = π/6·0.4021²·0.1608 = 13.613 L, 0.005 % below the oval's).
# - Water: fresh, 998.19 kg/m³ (the paper's Eq. 10), rated to 50 m, as paper-oval-hover.
# - Thrusters: paper-oval-hover's philosophy and models (Blue Robotics T200 data sheet at 12 V, catalog
#   model T200-12V: 36.4 N forward, 28.6 N reverse, 344 g, 0.188 L each). Four vectored horizontal
#   thrusters at ±45° in the plane z = 0 of the drag centre (the saucer's rim), at x = ±0.10 m and 35 mm
#   outboard of the rim (y = ±0.209 m); two verticals on the top mounting fore and aft (x = ±0.12 m) and
#   two on the bottom mounting port and starboard (y = ±0.09 m), as on the oval, 6 mm above or below the
#   surface. By symmetry every thrust line of surge, sway and heave passes through the centre of drag.
# - Mass: 15.09 kg, the same as paper-oval-hover, with the same battery and electronics. The hull volume
#   equals the oval's and the thrusters are the same, so it stays neutral: 13.613 L + 8 × 0.188 L =
#   15.117 L of displacement, B − W = −0.004 N. The battery 50 mm below the centre puts the CG about 10 mm
#   below the CB.
# - Hydrodynamics: none given. paper-oval-hover's calibrated surge damping and its lift/drag table belong
#   to the oval, so this preset lets the hull-based estimates apply: Lamb's added mass of an oblate
#   spheroid, Fossen's time-constant linear damping and Hoerner's drag coefficients; with no lift
#   table, lift is what the damping terms give and no stall angle is claimed.
# - Analysis warnings: none expected (full rank 6, every single thruster loss keeps rank 6).
# - Jets: the paper's layout blows jets onto the hull, and this preset keeps it as the paper draws it:
#   the top verticals' reverse jets (along +z) strike the hull below them and the bottom verticals'
#   forward jets the hull above them (jet checks, studio/vehicle/jets.py). The analysis cuts those limits
#   to what gets through, the verdict's jets line lists each with its share, and least-power allocation
#   lifts with the pair whose jets are clear (docs/thrusters-and-power.md).
schema_version: 1
name: paper-saucer-hover
description: The paper's 8-thruster hovering layout on its 13.6 L saucer hull — equal-volume twin of paper-oval-hover
body_origin: centre of the saucer hull
hull:
  shape: saucer
  diameter_m: 0.4021
  height_m: 0.1608
  centre_m: [0.0, 0.0, 0.0]
mass:
  mass_kg: 15.09
  components:
  - {name: battery, mass_kg: 3.0, position_m: [0.0, 0.0, 0.05]}
  - {name: electronics, mass_kg: 1.2, position_m: [0.0, 0.0, 0.0]}
thrusters:
- {name: h-front-starboard, model: T200-12V, position_m: [0.1, 0.209, 0.0], direction: [0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: h-front-port, model: T200-12V, position_m: [0.1, -0.209, 0.0], direction: [0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-aft-starboard, model: T200-12V, position_m: [-0.1, 0.209, 0.0], direction: [0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-aft-port, model: T200-12V, position_m: [-0.1, -0.209, 0.0], direction: [0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: v-top-front, model: T200-12V, position_m: [0.12, 0.0, -0.071], direction: [0.0, 0.0, 1.0]}
- {name: v-top-aft, model: T200-12V, position_m: [-0.12, 0.0, -0.071], direction: [0.0, 0.0, 1.0]}
- {name: v-bottom-starboard, model: T200-12V, position_m: [0.0, 0.09, 0.078], direction: [0.0, 0.0, 1.0]}
- {name: v-bottom-port, model: T200-12V, position_m: [0.0, -0.09, 0.078], direction: [0.0, 0.0, 1.0]}
water:
  kind: fresh
  max_depth_m: 50.0
analysis:
  speeds_m_s: [0.4, 0.8, 1.2]
