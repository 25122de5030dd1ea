# The paper's oval AUV, longer or shorter and lighter or heavier: how hull length and mass trade buoyancy
# (neutral mass = ρ·V grows with the length), BG and the allocation (the thrusters stay where they are).
# 5 × 5 = 25 variants. Run: auv-studio sweep sweeps/oval-length-mass.yaml  (see docs/sweep.md)
name: oval length × mass
description: The paper's oval hull from 0.46 m to 0.70 m long, 13.5 kg to 17.5 kg, thrusters fixed.
base: paper-oval-hover
mode: grid
variables:
  - field: hull.length_m
    values: [0.46, 0.52, 0.58, 0.64, 0.70]
  - field: mass.mass_kg
    range: {min: 13.5, max: 17.5, steps: 5}
