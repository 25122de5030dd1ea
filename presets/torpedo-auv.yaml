# torpedo-auv — a hover-capable torpedo AUV: a stern thruster and four tunnel thrusters; every DoF but roll.
#
# Sources and derivations (an approximation; see docs/design-schema.md):
# - Layout: the hover-capable torpedo AUV with a stern propeller and through-body tunnel thrusters, two
#   lateral and two vertical, fore and aft of the centre (as on Delphin2, University of Southampton).
#   Sizes, positions and masses are this preset's own, not any vehicle's: a REMUS-100-class body,
#   1.4 m × 0.19 m. Stern thruster 60 mm behind the tail on the axis; lateral tunnels at x = ±0.50 m and
#   vertical tunnels at x = ±0.40 m, all on the hull axis (mount: tunnel), so the surge, sway and heave
#   lines of thrust pass through the centre of drag.
# - Thrusters: main, Blue Robotics T200 data sheet at 12 V (catalog model T200-12V: 36.4 N forward,
#   28.6 N reverse, 344 g, 0.188 L); tunnels, Blue Robotics T100 data sheet at 12 V (catalog model
#   T100-12V: 23.1 N forward, 18.1 N reverse, 295 g, 0.160 L each). One 12 V bus for all five.
# - Hull: a cylinder with hemispherical ends, 1.4 m overall, 0.19 m diameter: V = π·0.095²·1.21 +
#   4/3·π·0.095³ = 37.898 L. It is the hull's envelope: the schema has no way to subtract the four
#   flooded tunnel bores (about 1.5 L each for a 0.1 m bore across 0.19 m), so a real build of this
#   design would need about 5 L more foam (or 5 kg less mass) than the analysis says.
# - Water: sea, 1025 kg/m³, rated to 100 m.
# - Mass: chosen for neutral buoyancy: m = ρ·V = 1025 × (37.898 L + 0.188 L + 4 × 0.160 L) = 39.694 kg
#   (B − W ≈ 0). The battery 45 mm below the axis puts the CG below the CB (BG ≈ 7 mm); battery and
#   electronics are placed along x so that the CG sits under the CB and the vehicle trims level
#   despite the stern thruster's overhang.
# - Hydrodynamics: none given; the hull-based estimates apply (no fins are modelled).
# - Analysis warnings, all expected for this layout: "roll cannot be controlled" (every thrust line
#   meets the hull axis, so no thruster makes a roll moment: rank 5; roll is held by BG alone);
#   "losing thruster 'stern' loses surge" (the only surge thruster); "losing thruster
#   'tunnel-lateral-front' / 'tunnel-lateral-aft' loses sway, yaw" and "losing thruster
#   'tunnel-vertical-front' / 'tunnel-vertical-aft' loses heave, pitch" (each pair makes its two DoF
#   only together).
# - Jets: the stern propeller's reverse jet (along +x) washes forward over the tail cone, as on every
#   single-screw torpedo AUV whose propeller sits on the hull's axis (REMUS 100 included); no stand-off
#   clears it. The analysis cuts the stern's reverse limit to what gets through and the verdict's jets
#   line says so; the tunnel thrusters' jets run through their tunnels by design.
schema_version: 1
name: torpedo-auv
description: Hover-capable torpedo AUV (approximate) — stern T200 + 2 lateral and 2 vertical T100 tunnel thrusters, no roll control
body_origin: centre of the hull, on its axis
hull:
  shape: cylinder
  length_m: 1.4
  diameter_m: 0.19
  ends: rounded
  centre_m: [0.0, 0.0, 0.0]
mass:
  mass_kg: 39.694
  components:
  - {name: battery, mass_kg: 6.0, position_m: [-0.106, 0.0, 0.045]}
  - {name: electronics, mass_kg: 2.5, position_m: [0.3, 0.0, 0.0]}
thrusters:
- {name: stern, model: T200-12V, position_m: [-0.76, 0.0, 0.0], direction: [1.0, 0.0, 0.0]}
- {name: tunnel-lateral-front, model: T100-12V, mount: tunnel, position_m: [0.5, 0.0, 0.0], direction: [0.0, 1.0, 0.0]}
- {name: tunnel-lateral-aft, model: T100-12V, mount: tunnel, position_m: [-0.5, 0.0, 0.0], direction: [0.0, 1.0, 0.0]}
- {name: tunnel-vertical-front, model: T100-12V, mount: tunnel, position_m: [0.4, 0.0, 0.0], direction: [0.0, 0.0, 1.0]}
- {name: tunnel-vertical-aft, model: T100-12V, mount: tunnel, position_m: [-0.4, 0.0, 0.0], direction: [0.0, 0.0, 1.0]}
water:
  kind: sea
  max_depth_m: 100.0
analysis:
  speeds_m_s: [0.4, 0.8, 1.2]
