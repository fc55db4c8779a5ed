"""Numba kernels of the grid solver: pure functions on float64 arrays, one set of JIT options.

Every kernel and its callees live in one module (numba's cache does not notice edits in a
callee of another module).
"""

JIT_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)

# Kernels whose outer loop runs over independent grid nodes (results do not depend on the
# number of threads: no reductions across threads).
PARALLEL_OPTIONS = dict(JIT_OPTIONS, parallel=True)
