"""Studies over many runs or scenes: parameter sweeps, replicas (the chaos floor), speed against error
(bench), bare LAMMPS baselines, cross-checks against the reference kernel and LIGGGHTS, two-body
scenes."""
