"""The physics of the coupling, free of any backend: geometry, switching, identity, collision rule, thermostat, random numbers."""
