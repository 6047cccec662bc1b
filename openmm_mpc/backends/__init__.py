"""Backends: each turns the scene's parts into OpenMM forces (reference: stock OpenMM forces and NumPy; native: the C++ plugin)."""
