"""The buffer (thermodynamic) force: its table, its file format and the iteration that flattens the density."""
