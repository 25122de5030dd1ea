# simple-3-rov — a minimal 3-thruster mini-ROV (2 horizontal + 1 vertical) that controls exactly surge, heave and yaw.
#
# Sources and derivations (an approximation; see docs/design-schema.md):
# - Layout: the classic three-thruster mini-ROV of the OpenROV 2.x kit (public project documentation):
#   two horizontal thrusters aft, port and starboard, for surge and (by differential thrust) yaw, and one
#   vertical thruster on the centre line for heave. Sizes, positions and thrusters here are this preset's
#   own approximations, not OpenROV's parts: horizontals at x = −0.10 m, y = ±0.09 m in the plane z = 0,
#   the vertical at the hull centre, so its line of thrust passes through the centre of drag. The
#   vertical is mounted as the OpenROV 2.8 mounts it, in the opening through the middle of the body, so
#   its jet runs through the body and meets no hull (mount: tunnel; placed on top of the tube, 70 mm
#   above the axis, its reverse jet struck the tube and kept a few per cent of that thrust).
# - Thrusters: Blue Robotics T100 data sheet at 12 V (catalog model T100-12V: 23.1 N forward, 18.1 N
#   reverse, 295 g, 0.160 L each).
# - Hull: a flat-ended cylinder 0.30 m × 0.10 m (a 4-inch electronics tube with its end caps; the
#   OpenROV 2.8 is about 0.30 × 0.20 × 0.15 m overall), V = π/4·0.1²·0.3 = 2.356 L.
# - Water: fresh, 998.19 kg/m³, rated to 100 m.
# - Mass: chosen for neutral buoyancy: m = ρ·V = 998.19 × (2.356 L + 3 × 0.160 L) = 2.831 kg (B − W ≈ 0),
#   near the OpenROV 2.8's ~2.6 kg. The battery low in the tube and a small ballast weight on the skids put
#   the CG below the CB (BG ≈ 8 mm), which is what keeps roll and pitch level: no thruster acts on them.
#   The electronics (with the camera) sit 90 mm forward so that the CG is under the CB despite the two
#   aft thrusters; with them amidships the vehicle would trim 49° nose-up. The ballast hangs 10 mm below
#   the tube on the skids, so it is an external component (a point: its ~18 cm³ of lead is neglected).
# - Analysis warnings, all expected for this layout: "sway cannot be controlled", "roll cannot be
#   controlled" and "pitch cannot be controlled" (rank 3: the horizontals push only along x in the plane
#   z = 0 and the vertical's line passes through the origin); "losing thruster 'h-starboard' / 'h-port'
#   loses surge, yaw" (one horizontal alone makes surge and yaw only together) and "losing thruster
#   'v-centre' loses heave" (it is the only vertical).
schema_version: 1
name: simple-3-rov
description: Minimal 3-thruster mini-ROV (OpenROV-style, approximate) — 2 horizontal + 1 vertical T100, controls surge, heave, yaw
body_origin: centre of the hull tube, in the plane of the horizontal thrusters
hull:
  shape: cylinder
  length_m: 0.3
  diameter_m: 0.1
  ends: flat
  centre_m: [0.0, 0.0, 0.0]
mass:
  mass_kg: 2.831
  components:
  - {name: battery, mass_kg: 0.6, position_m: [0.0, 0.0, 0.035]}
  - {name: electronics, mass_kg: 0.3, position_m: [0.09, 0.0, 0.0]}
  - {name: ballast, mass_kg: 0.2, position_m: [0.0, 0.0, 0.06], kind: ballast, mount: external}
thrusters:
- {name: h-starboard, model: T100-12V, position_m: [-0.1, 0.09, 0.0], direction: [1.0, 0.0, 0.0]}
- {name: h-port, model: T100-12V, position_m: [-0.1, -0.09, 0.0], direction: [1.0, 0.0, 0.0]}
- {name: v-centre, model: T100-12V, mount: tunnel, position_m: [0.0, 0.0, 0.0], direction: [0.0, 0.0, 1.0]}
water:
  kind: fresh
  max_depth_m: 100.0
analysis:
  speeds_m_s: [0.4, 0.8, 1.2]
