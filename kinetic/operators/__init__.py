"""Discrete operators of the kinetic equation: collisions and the Fokker-Planck bath."""
