"""Running chains in run directories: one stage (scratch directory, resume, atomic swap), its manifest
and parent checks, a whole chain and its summary, the progress line, status and the cost estimate."""
