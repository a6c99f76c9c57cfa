"""The physics of the report, free of any engine: contact law and its parameters, time step, mixture
and packing, material grading, moisture models, settling rule, analysis of the outputs, translation
to field targets and its calibration."""
