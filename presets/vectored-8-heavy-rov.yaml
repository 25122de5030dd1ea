# vectored-8-heavy-rov — a BlueROV2-Heavy-like ROV: 4 vectored horizontal + 4 corner vertical thrusters, full 6 DoF.
#
# Sources and derivations (an approximation, not Blue Robotics' own model; see docs/design-schema.md):
# - Layout: Blue Robotics BlueROV2 Heavy Configuration (public product documentation): the standard
#   BlueROV2's four 45° vectored horizontal thrusters plus four vertical thrusters at the corners of the
#   frame, which add pitch control. Positions are approximate, after community simulation models
#   (horizontals at x = ±0.15 m, y = ±0.10 m; verticals at x = ±0.12 m, y = ±0.22 m), all in the plane
#   z = 0 through the hull centre. Each thruster's positive direction is its ArduSub motor's
#   (SUB_FRAME_VECTORED_6DOF, libraries/AP_Motors/AP_Motors6DOF.cpp): the front pair, motors 1 and 2,
#   push aft and outwards at positive thrust, so the export is the firmware's factor table exactly.
# - Thrusters: Blue Robotics T200 data sheet at 16 V (catalog model T200-16V: 51.5 N forward, 40.2 N
#   reverse, 344 g, 0.188 L each). The vehicle runs on a 14.8 V battery, so its real bollard thrust is
#   somewhat lower; the 16 V sheet is the nearest catalog entry.
# - Hull: the open frame cannot be a watertight hull, so the hull here is an approximation of the frame's
#   buoyancy block — a flat-ended cylinder as long as the vehicle (0.457 m) whose volume is what the
#   vehicle displaces: diameter 0.169 m, V = π/4·0.169²·0.457 = 10.251 L. The hull-based drag and
#   added-mass estimates are therefore those of this cylinder, not of the open frame (whose drag is
#   higher).
# - Water: sea, 1025 kg/m³, rated to 100 m (the standard acrylic enclosure).
# - Mass: 12.049 kg (the Heavy's extra thrusters and foam over the standard vehicle's ~11 kg; approximate),
#   chosen for neutral buoyancy: m = ρ·V = 1025 × (10.251 L + 8 × 0.188 L) = 12.049 kg (B − W ≈ 0). The
#   battery tube below the main tube and lead ballast on the skids put the CG below the CB (BG ≈ 16 mm).
#   Both sit outside the main tube, so they are external components, given as points: the battery
#   tube's and the lead's own displacement is left out, as before.
# - Analysis warnings: none expected (rank 6; losing any one thruster keeps rank 6).
schema_version: 1
name: vectored-8-heavy-rov
description: BlueROV2-Heavy-like open-frame ROV (approximate) — 4 vectored horizontal + 4 corner vertical T200s, full 6-DoF
body_origin: centre of the buoyancy block, in the plane of the thrusters
hull:
  shape: cylinder
  length_m: 0.457
  diameter_m: 0.169
  ends: flat
  centre_m: [0.0, 0.0, 0.0]
mass:
  mass_kg: 12.049
  components:
  - {name: battery, mass_kg: 1.1, position_m: [0.0, 0.0, 0.09], kind: battery, mount: external}
  - {name: electronics, mass_kg: 1.0, position_m: [0.0, 0.0, 0.0]}
  - {name: ballast, mass_kg: 0.8, position_m: [0.0, 0.0, 0.12], kind: ballast, mount: external}
thrusters:
- {name: h-front-starboard, model: T200-16V, position_m: [0.15, 0.1, 0.0], direction: [-0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-front-port, model: T200-16V, position_m: [0.15, -0.1, 0.0], direction: [-0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: h-aft-starboard, model: T200-16V, position_m: [-0.15, 0.1, 0.0], direction: [0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-aft-port, model: T200-16V, position_m: [-0.15, -0.1, 0.0], direction: [0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: v-front-starboard, model: T200-16V, position_m: [0.12, 0.22, 0.0], direction: [0.0, 0.0, 1.0]}
- {name: v-front-port, model: T200-16V, position_m: [0.12, -0.22, 0.0], direction: [0.0, 0.0, 1.0]}
- {name: v-aft-starboard, model: T200-16V, position_m: [-0.12, 0.22, 0.0], direction: [0.0, 0.0, 1.0]}
- {name: v-aft-port, model: T200-16V, position_m: [-0.12, -0.22, 0.0], direction: [0.0, 0.0, 1.0]}
water:
  kind: sea
  max_depth_m: 100.0
analysis:
  speeds_m_s: [0.4, 0.8, 1.2]
