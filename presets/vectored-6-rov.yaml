# vectored-6-rov — a BlueROV2-like ROV: 4 vectored horizontal + 2 vertical thrusters; pitch not controllable.
#
# Sources and derivations (an approximation, not Blue Robotics' own model; see docs/design-schema.md):
# - Layout: Blue Robotics BlueROV2, standard configuration (public product documentation; frame 0.457 ×
#   0.338 × 0.254 m): four horizontal thrusters at the frame corners angled 45° ("vectored"), two vertical
#   thrusters in the side panels on the transverse centre line. The Gazebo model of the vehicle for
#   ArduSub's simulator (clydemcqueen/bluerov2_gz, models/bluerov2/configs.yaml) puts the horizontals at
#   x = ±0.14 m, y = ±0.092 m in the plane of the origin and the verticals at x = 0, y = ±0.109 m (77 mm
#   above that plane), around the real 4-inch electronics tube. Here all six lie in the plane z = 0 (a
#   vertical's height changes none of its ArduSub factors).
# - Mounting: the hull below stands for the whole frame's buoyancy, so it is fatter than that tube and runs
#   the vehicle's full length; at the model's positions the horizontals' inboard jets struck its side at
#   45° (each kept 54 % of its forward thrust). The horizontals therefore stand on stand-offs at the
#   frame's corners, x = ±0.21 m, y = ±0.16 m, where each jet's axis passes the hull's end rim 42 mm off
#   (more than the 38 mm propeller radius), and the verticals at y = ±0.125 m, their axes 43 mm clear of
#   its side. No jet meets the hull or another thruster: the nearest, a horizontal's intake side 54° off a
#   vertical 0.21 m away, would cost that vertical 0.5 % (Dang & Laheij), far below the 5 % the analysis
#   neglects.
# - Thrust directions and order reproduce ArduSub's own BlueROV2 frame exactly: the SUB_FRAME_VECTORED table
#   in ArduPilot's libraries/AP_Motors/AP_Motors6DOF.cpp (AP_Motors6DOF::setup_motors), motors 1-6 = the
#   thrusters below in order. On a positive command the thrust on the vehicle points aft and to starboard
#   for motor 1 (front starboard), aft and to port for motor 2 (front port), forward and to starboard for
#   motor 3 (aft starboard), forward and to port for motor 4 (aft port) and down for the verticals 5
#   (starboard) and 6 (port); so the `ardusub` export of this file gives that table's factors (roll,
#   pitch, yaw, throttle, forward, lateral) to the digit.
# - Thrusters: Blue Robotics T200 data sheet at 16 V (catalog model T200-16V: 51.5 N forward, 40.2 N
#   reverse, 344 g, 0.188 L each). The BlueROV2 runs on a 14.8 V battery, so its real bollard thrust is
#   somewhat lower; the 16 V sheet is the nearest catalog entry.
# - Hull: the open frame cannot be a watertight hull, so the hull here is an approximation of the frame's
#   buoyancy block — a flat-ended cylinder as long as the vehicle (0.457 m) whose volume is what the
#   vehicle displaces: diameter 0.164 m, V = π/4·0.164²·0.457 = 9.654 L. The real frame is 0.457 ×
#   0.338 × 0.254 m; a solid of that size would displace 20–40 L and ask for twice the real mass. The
#   hull-based drag and added-mass estimates are therefore those of this cylinder, not of the open frame
#   (whose drag is higher).
# - Water: sea, 1025 kg/m³, rated to 100 m (the standard acrylic enclosure).
# - Mass: 11.051 kg, close to the real vehicle's roughly 10–11 kg in air, chosen for neutral buoyancy:
#   m = ρ·V = 1025 × (9.654 L + 6 × 0.188 L) = 11.051 kg (B − W ≈ 0). The battery tube below the main
#   tube and lead ballast on the skids put the CG below the CB (BG ≈ 18 mm); the real vehicle's foam on
#   top raises its CB further, which this uniform block leaves out.
#   Both sit outside the main tube, so they are external components, given as points: the battery
#   tube's and the lead's own displacement is left out, as before.
# - Analysis warnings, all expected for this layout: "pitch cannot be controlled" (both verticals sit on
#   the transverse centre line and the horizontals push in the plane z = 0, so no thruster makes a pitch
#   moment: rank 5; the vehicle relies on its BG to stay level), and "losing thruster 'v-starboard' /
#   'v-port' loses heave, roll" (one vertical alone makes heave and roll only together).
schema_version: 1
name: vectored-6-rov
description: BlueROV2-like open-frame ROV (approximate) — 4 vectored horizontal + 2 vertical T200s, pitch not controllable
body_origin: centre of the buoyancy block, in the plane of the horizontal thrusters
hull:
  shape: cylinder
  length_m: 0.457
  diameter_m: 0.164
  ends: flat
  centre_m: [0.0, 0.0, 0.0]
mass:
  mass_kg: 11.051
  components:
  - {name: battery, mass_kg: 1.1, position_m: [0.0, 0.0, 0.09], kind: battery, mount: external}
  - {name: electronics, mass_kg: 1.0, position_m: [0.0, 0.0, 0.0]}
  - {name: ballast, mass_kg: 0.8, position_m: [0.0, 0.0, 0.12], kind: ballast, mount: external}
thrusters:
- {name: h-front-starboard, model: T200-16V, position_m: [0.21, 0.16, 0.0], direction: [-0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-front-port, model: T200-16V, position_m: [0.21, -0.16, 0.0], direction: [-0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: h-aft-starboard, model: T200-16V, position_m: [-0.21, 0.16, 0.0], direction: [0.7071067811865475, 0.7071067811865475, 0.0]}
- {name: h-aft-port, model: T200-16V, position_m: [-0.21, -0.16, 0.0], direction: [0.7071067811865475, -0.7071067811865475, 0.0]}
- {name: v-starboard, model: T200-16V, position_m: [0.0, 0.125, 0.0], direction: [0.0, 0.0, 1.0]}
- {name: v-port, model: T200-16V, position_m: [0.0, -0.125, 0.0], direction: [0.0, 0.0, 1.0]}
water:
  kind: sea
  max_depth_m: 100.0
analysis:
  speeds_m_s: [0.4, 0.8, 1.2]
