"""Reference backend: stock OpenMM custom forces plus NumPy, driven from a reporter."""
