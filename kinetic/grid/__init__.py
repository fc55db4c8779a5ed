"""Velocity grids of the kinetic solver: radial grids (``radial``), accuracy presets (``presets``),
Cartesian grids for anisotropic states (``cartesian``)."""
