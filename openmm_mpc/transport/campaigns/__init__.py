"""Simulation campaigns that measure transport coefficients (the formulas they use live one level up)."""
