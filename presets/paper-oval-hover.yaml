# paper-oval-hover — the 6-DoF hovering AUV with an oval hull of the source paper, the studio's default design.
#
# Sources and derivations (see ../shared notes and docs/design-schema.md):
# - Hull: an oval (tri-axial ellipsoid) of 13.6 L. The paper's Re_V = U·V^(1/3)/ν of 9.53e4 at 0.4 m/s and
#   2.86e5 at 1.2 m/s with ν = 1.002e-6 m²/s (fresh water at 293.2 K, its Table 2) give V^(1/3) = 0.2388 m,
#   V ≈ 13.6 L. Semi-axes in the ratio 2.6 : 1.25 : 1 fit the paper's drag-versus-pitch growth:
#   0.52 × 0.25 × 0.20 m, V = π/6·0.52·0.25·0.20 = 13.61 L.
# - Water: fresh, 998.19 kg/m³ (the paper's Eq. 10), rated to 50 m (591 kPa absolute).
# - Thrusters: the paper's philosophy — horizontal thrusters lateral and symmetric, vertical thrusters on the
#   top and bottom mountings, all acting through the centre of drag. Four vectored horizontal thrusters at
#   ±45° (surge, sway, yaw) in the plane z = 0 of the drag centre, two vertical thrusters on the top
#   mounting fore and aft (pitch) and two on the bottom, port and starboard (roll); all four verticals give
#   heave through the centre of drag. Limits from the Blue Robotics T200 data sheet at 12 V (catalog
#   model T200-12V: 36.4 N forward, 28.6 N reverse, 344 g, 0.188 L each).
# - Mass: neutrally buoyant — m = ρ·V for the hull plus thruster displacement (13.614 L + 8 × 0.188 L =
#   15.118 L) = 15.09 kg; the battery low in the hull puts the CG below the CB.
# - Surge damping calibrated to the paper's Fig. 11: 1.5 N of thrust against a 0.4 m/s opposing current
#   gives +0.18 m/s over ground, i.e. 0.58 m/s through the water, so −X_u·0.58 − X_u|u|·0.58² = 1.5 N.
#   X_u = −0.87 N·s/m is the time-constant estimate −(m − X_udot)/20 s; then X_u|u| = −2.959 kg/m.
# - Lift/drag tables: the paper's Figs. 12–14 — C_D grows 7.82, 32, 48, 91, 123 % from 0° to 10…50°; C_L
#   grows 41, 156, 203, 214 % from 10° to 20…50°, with the stall between 15° and 20°. C_D(0) = 0.1041 on
#   V^(2/3) follows from X_u|u|; C_L(10°) = 0.0638 is the viscous cross-flow estimate for this hull,
#   C_dc·(A_plan/V^(2/3))·sin²α·cos α with C_dc = 1.2 (Allen & Perkins 1951, NACA TR 1048), since the paper
#   prints no absolute value; C_L(15°) = 1.6·C_L(10°) is read off the shape of Fig. 12. In simulation the
#   lift follows this table; drag comes from the damping terms (the C_D column is for reference).
# - Jets: the paper's layout blows jets onto the hull, and this preset keeps it as the paper draws it:
#   the top verticals' reverse jets (along +z) strike the hull below them, the bottom verticals' forward
#   jets the hull above them, and each ±45° horizontal blows one way across the hull (jet checks,
#   studio/vehicle/jets.py). The analysis cuts those limits to what gets through, the verdict's jets line
#   lists each with its share, and least-power allocation lifts with the pair whose jets are clear
#   (docs/thrusters-and-power.md). A built vehicle would stand the verticals off or angle them.
schema_version: 1
name: paper-oval-hover
description: The paper's 6-DoF hovering AUV — 13.6 L oval hull, neutrally buoyant, 50 m rating, 8 thrusters
body_origin: centre of the oval hull
hull:
  shape: oval
  length_m: 0.52
  width_m: 0.25
  height_m: 0.2
  centre_m: [0.0, 0.0, 0.0]
mass:
  mass_kg: 15.09
  components:
  - {name: battery, mass_kg: 3.0, position_m: [0.0, 0.0, 0.05]}
  - {name: electronics, mass_kg: 1.2, position_m: [0.0, 0.0, 0.0]}
thrusters:
- {name: h-front-starboard, model: T200-12V, position_m: [0.1, 0.15, 0.0], direction: [0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: h-front-port, model: T200-12V, position_m: [0.1, -0.15, 0.0], direction: [0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-aft-starboard, model: T200-12V, position_m: [-0.1, 0.15, 0.0], direction: [0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-aft-port, model: T200-12V, position_m: [-0.1, -0.15, 0.0], direction: [0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: v-top-front, model: T200-12V, position_m: [0.12, 0.0, -0.095], direction: [0.0, 0.0, 1.0]}
- {name: v-top-aft, model: T200-12V, position_m: [-0.12, 0.0, -0.095], direction: [0.0, 0.0, 1.0]}
- {name: v-bottom-starboard, model: T200-12V, position_m: [0.0, 0.09, 0.075], direction: [0.0, 0.0, 1.0]}
- {name: v-bottom-port, model: T200-12V, position_m: [0.0, -0.09, 0.075], direction: [0.0, 0.0, 1.0]}
water:
  kind: fresh
  max_depth_m: 50.0
hydrodynamics:
  linear_damping: {X_u: -0.87}
  quadratic_damping: {X_u|u|: -2.959}
  lift_drag:
    alpha_deg: [0.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0]
    lift_coefficient: [0.0, 0.0638, 0.1021, 0.09, 0.1633, 0.1933, 0.2003]
    drag_coefficient: [0.1041, 0.1122, 0.1197, 0.1374, 0.1541, 0.1988, 0.2321]
analysis:
  speeds_m_s: [0.4, 0.8, 1.2]
