# vectored-8-heavy-rov — a BlueROV2-Heavy-like ROV: 4 vectored horizontal + 4 corner vertical thrusters, full 6 DoF.
#
# Sources and derivations (an approximation, not Blue Robotics' own model; see docs/design-schema.md):
# - Layout: Blue Robotics BlueROV2 Heavy Configuration (public product documentation; 0.457 × 0.571 ×
#   0.254 m): the standard BlueROV2's four 45° vectored horizontal thrusters at the frame's corners plus
#   four vertical thrusters at the corners of the side modules, outboard of the electronics tube, which
#   add pitch control. The Gazebo model of the vehicle for ArduSub's simulator (clydemcqueen/bluerov2_gz,
#   models/bluerov2_heavy/configs.yaml) puts the horizontals at x = ±0.14 m, y = ±0.092 m in the plane of
#   the origin and the verticals at x = ±0.118 m, y = ±0.215 m, 64 mm above that plane.
# - Mounting: the hull below stands for the whole frame's buoyancy, so it is fatter than the real tube and
#   runs the vehicle's full length; at the model's positions the horizontals' inboard jets struck its side
#   at 45° (each kept 54 % of its forward thrust). The horizontals therefore stand on stand-offs at the
#   frame's corners, x = ±0.21 m, y = ±0.16 m, in the plane z = 0, where each jet's axis passes the hull's
#   end rim 40 mm off (more than the 38 mm propeller radius). The verticals keep the model's x = ±0.118 m,
#   y = ±0.215 m, 130 mm outboard of the hull's side, but sit 100 mm above the horizontals (z = −0.1 m):
#   64 mm up, each stood 34° off its horizontal's outboard (intake-side) jet and lost 6 % of its thrust to
#   it; 100 mm up it is 45° off, 0.147 m away, and would lose 1.9 % (Dang & Laheij), below the 5 % the
#   analysis neglects. No jet meets the hull or another thruster.
# - Thrust directions and order: each thruster's positive direction is its ArduSub motor's
#   (SUB_FRAME_VECTORED_6DOF, libraries/AP_Motors/AP_Motors6DOF.cpp): the front pair, motors 1 and 2,
#   push aft and outwards at positive thrust, the aft pair, 3 and 4, forward and outwards, and the
#   verticals 5-8 (front starboard, front port, aft starboard, aft port) down. The horizontals lie in the
#   plane of the origin and the verticals push along z, so the `ardusub` export is the firmware's factor
#   table exactly (the verticals' height changes no factor).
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
#   battery tube below the main tube and lead ballast on the skids put the CG below the CB (BG ≈ 11 mm; the
#   verticals up in the side modules raise the CG more than the CB). Both sit outside the main tube, so
#   they are external components, given as points: the battery tube's and the lead's own displacement is
#   left out, as before.
# - Analysis warnings: none expected (rank 6; losing any one thruster keeps rank 6).
schema_version: 1
name: vectored-8-heavy-rov
description: BlueROV2-Heavy-like open-frame ROV (approximate) — 4 vectored horizontal + 4 corner vertical T200s, full 6-DoF
body_origin: centre of the buoyancy block, in the plane of the horizontal thrusters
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
- {name: h-front-starboard, model: T200-16V, position_m: [0.21, 0.16, 0.0], direction: [-0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-front-port, model: T200-16V, position_m: [0.21, -0.16, 0.0], direction: [-0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: h-aft-starboard, model: T200-16V, position_m: [-0.21, 0.16, 0.0], direction: [0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-aft-port, model: T200-16V, position_m: [-0.21, -0.16, 0.0], direction: [0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: v-front-starboard, model: T200-16V, position_m: [0.118, 0.215, -0.1], direction: [0.0, 0.0, 1.0]}
- {name: v-front-port, model: T200-16V, position_m: [0.118, -0.215, -0.1], direction: [0.0, 0.0, 1.0]}
- {name: v-aft-starboard, model: T200-16V, position_m: [-0.118, 0.215, -0.1], direction: [0.0, 0.0, 1.0]}
- {name: v-aft-port, model: T200-16V, position_m: [-0.118, -0.215, -0.1], direction: [0.0, 0.0, 1.0]}
water:
  kind: sea
  max_depth_m: 100.0
analysis:
  speeds_m_s: [0.4, 0.8, 1.2]
