"""openmm-mpc: a Lennard-Jones fluid coupled to a Multi-Particle Collision fluid in OpenMM.

Build a :class:`Scene` (or take :meth:`Scene.default`), turn it into an OpenMM System with
:func:`build_model`, and run it in a plain ``openmm.app.Simulation``::

    import openmm_mpc
    model = openmm_mpc.build_model(openmm_mpc.Scene.default())
    simulation = model.create_simulation()
    simulation.step(1000)
"""

from openmm_mpc.physics.geometry import SlabGeometry, SphereGeometry
from openmm_mpc.physics.identity import ConstantIdentity, PositionIdentity, RandomWalkIdentity
from openmm_mpc.model import CoupledModel, build_model
from openmm_mpc.physics.collision import MBSThermostat, SRDCollision
from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.scene.scene import ExecutionSettings, LennardJones, PeriodicBox, RunSettings, Scene, StatePoint
from openmm_mpc.physics.switching import CosSquaredSwitching
from openmm_mpc.scene.region_change import FollowAtoms, GeometrySchedule
from openmm_mpc.scene.body_force import BodyForce
from openmm_mpc.solute import Solute, solvate

__version__ = "0.1.0"

__all__ = ["Scene", "LennardJones", "StatePoint", "PeriodicBox", "RunSettings", "ExecutionSettings",
           "SlabGeometry", "SphereGeometry", "CosSquaredSwitching",
           "SRDCollision", "MBSThermostat", "PositionIdentity", "ConstantIdentity", "RandomWalkIdentity",
           "GeometrySchedule", "FollowAtoms", "BodyForce", "CoupledModel", "build_model", "ProfileReporter",
           "Solute", "solvate"]
