"""Solvers of the discrete equations: steady states (Newton with pseudo-transient continuation)."""
