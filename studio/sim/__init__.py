"""6-DoF simulation: the Fossen model, thruster dynamics, bounded allocation and control."""
