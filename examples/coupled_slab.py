"""A coupled LJ–MPC slab in a plain openmm.app.Simulation, with standard and openmm-mpc reporters.

    python examples/coupled_slab.py

What the output looks like: a StateDataReporter line every 500 steps (temperature near the scene's
154 K), then one line per fourth profile bin, ``x = … nm   n = … nm^-3   T = … K``, from x near 0
to near 11.4 nm. This scene has no buffer force (the shipped table belongs to the default 2.1 nm
slab, not this 2.8 nm one), so the density is not flat: below the target 20.10 nm^-3 in and next
to the slab, above it in the MPC region, while T stays near 154 K everywhere. That is the
depletion the buffer force fixes: iterate one for this scene with ``openmm-mpc equilibrate``, or
run ``openmm-mpc run`` (the default slab with its shipped table) to see a flat profile.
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
