"""openmm-mpc: a Lennard-Jones fluid coupled to a Multi-Particle Collision fluid in OpenMM.

Build a :class:`Scene` (or take :meth:`Scene.default`), turn it into an OpenMM System with
:func:`build_model`, and run it in a plain ``openmm.app.Simulation``::

    import openmm_mpc
    model = openmm_mpc.build_model(openmm_mpc.Scene.default())
    simulation = model.create_simulation()
    simulation.step(1000)
"""

from .geometry import SlabGeometry
from .identity import ConstantIdentity, PositionIdentity, RandomWalkIdentity
from .model import CoupledModel, build_model
from .mpc import MBSThermostat, SRDCollision
from .reporters import ProfileReporter
from .scene import LennardJones, PeriodicBox, RunSettings, Scene, StatePoint
from .switching import CosSquaredSwitching

__version__ = "0.1.0"

__all__ = ["Scene", "LennardJones", "StatePoint", "PeriodicBox", "RunSettings", "SlabGeometry", "CosSquaredSwitching",
           "SRDCollision", "MBSThermostat", "PositionIdentity", "ConstantIdentity", "RandomWalkIdentity",
           "CoupledModel", "build_model", "ProfileReporter"]
