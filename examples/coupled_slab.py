"""A coupled LJ–MPC slab in a plain openmm.app.Simulation, with standard and openmm-mpc reporters.

    python examples/coupled_slab.py
"""

import sys

import openmm.app as app
from openmm import unit

import openmm_mpc

scene = openmm_mpc.Scene.default().replace(steps=2000, seed=7)
scene = scene.replace(geometry=openmm_mpc.SlabGeometry(atomistic_width=2.8 * unit.nanometer,
                                                       buffer_width=1.4 * unit.nanometer))
model = openmm_mpc.build_model(scene)

simulation = app.Simulation(model.topology, model.system, model.integrator(), model.platform("CPU"))
simulation.context.setPositions(model.positions)
simulation.context.setVelocities(model.velocities)
model.attach(simulation)  # the coupling: collisions and identity updates between steps

profiles = openmm_mpc.ProfileReporter(model, report_interval=50, start_step=500)
simulation.reporters.append(profiles)
simulation.reporters.append(app.StateDataReporter(sys.stdout, 500, step=True, temperature=True, speed=True))
simulation.step(scene.run.steps)

result = profiles.profiles()
for x, density, temperature in zip(result["x_nm"][::4], result["number_density_nm3"][::4], result["temperature_K"][::4]):
    print(f"x = {x:5.2f} nm   n = {density:6.2f} nm^-3   T = {temperature:6.1f} K")
