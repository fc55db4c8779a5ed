"""Defaults of a homogeneous DSMC run (a module without heavy imports, for the command line)."""

#: default number of particles (all species together)
DEFAULT_PARTICLES = 50_000
#: default simulated time, in mean free times tau_c at T_b (docs/physics.md#units)
DEFAULT_TIME_MFT = 2000.0
#: default sampling interval, in mean free times
DEFAULT_SAMPLE_MFT = 2.0
