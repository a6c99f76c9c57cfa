"""Cross-checks (DESIGN 6): the same two-body scenes on LAMMPS and on the reference
kernel at several time steps, against the analytic values where they exist.

Each scene is described once from the chain configuration (materials, damping, friction) and
run by both engines; each observable gives one row: scene, observable, dt, analytic, LAMMPS,
kernel, their relative differences, and each engine's wall time.
"""
