"""The seed's hydrodynamics check: every particle has the same intermediate identity w = 0.5.

Every pair interacts with a quarter of the LJ force and every cell collides with probability 0.5;
the run writes an mdtraj HDF5 trajectory with velocities for a VACF analysis.

    python examples/intermediate_identity.py
"""

import mdtraj.reporters
from openmm import unit

import openmm_mpc

scene = openmm_mpc.Scene.default().replace(identity=openmm_mpc.ConstantIdentity(0.5), steps=1000)
model = openmm_mpc.build_model(scene)
simulation = model.create_simulation()
simulation.reporters.append(mdtraj.reporters.HDF5Reporter("intermediate_identity.h5", 10, velocities=True,
                                                          enforcePeriodicBox=False))
simulation.step(scene.run.steps)
simulation.reporters[-1].close()
state = simulation.context.getState(getEnergy=True)
print("kinetic temperature (K):",
      2 * state.getKineticEnergy().value_in_unit(unit.kilojoule_per_mole) / (3 * scene.n_particles * scene.kT / scene.state.temperature))
