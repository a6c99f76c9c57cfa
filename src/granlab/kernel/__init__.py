"""granlab's in-house reference kernel (written from the report's equations, not from LAMMPS)."""
