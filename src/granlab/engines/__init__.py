"""The engine boundary: LAMMPS (the wheel, in-process or mpiexec) and LIGGGHTS behind one protocol,
granlab's C++ plugin (cpp/) and its build, the deck templates' renderer, the body fix's shapes and
outputs by name, and the engines' file formats."""
