"""The seed's hydrodynamics check: every particle has the same intermediate identity w = 0.5.

Every pair interacts with a quarter of the LJ force and every cell collides with probability 0.5.
The run writes an mdtraj HDF5 trajectory with velocities, and accumulates the VACF and the
transverse current on the fly, from which it prints D, ν and the VACF at a few lags beside the
predicted hydrodynamic tail (validation/vacf_tails.py does this with enough statistics).

    python examples/intermediate_identity.py

What the output looks like: the kinetic temperature from C(0) beside its 154 K target (close to
it); D and ν in nm^2/ps, each with its error (this short run gives errors of tens of percent);
then C/C0 at lags of 1, 3, 6 and 10 ps with its error, beside the predicted hydrodynamic tail (positive, decaying
with the lag); at the longest lags this short run's C/C0 is mostly noise, which is why
validation/vacf_tails.py runs far longer. It
also writes ``intermediate_identity.h5`` (positions and velocities every 10 steps) in the current
directory.
"""

import mdtraj.reporters

import openmm_mpc
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.analysis.correlation import TransverseCurrentReporter, VelocityAutocorrelationReporter
from openmm_mpc.transport.tails import periodic_box_tail

scene = openmm_mpc.Scene.default().replace(identity=openmm_mpc.ConstantIdentity(0.5), steps=6000)
model = openmm_mpc.build_model(scene)
simulation = model.create_simulation()
simulation.step(1000)  # equilibrate
vacf = VelocityAutocorrelationReporter(10, max_lag=100, block_samples=120, n_blocks=5, start_step=1000)
current = TransverseCurrentReporter(model.masses, scene.box.lengths[0], 10, start_step=1000)
simulation.reporters += [vacf, current,
                         mdtraj.reporters.HDF5Reporter("intermediate_identity.h5", 10, velocities=True,
                                                       enforcePeriodicBox=False)]
simulation.step(scene.run.steps)
simulation.reporters[-1].close()

dt = scene.run.time_step
diffusion = vacf.diffusion(dt)
nu = current.kinematic_viscosity(dt, max_lag=100)
print(f"kinetic temperature {vacf.vacf()[0] * scene.lennard_jones.mass / BOLTZMANN:.1f} K (target {scene.state.temperature} K)")
print(f"D = {diffusion} nm^2/ps, nu = {nu} nm^2/ps (short run: large errors)")
c, error = vacf.normalized()
times = vacf.lag_times(dt)
predicted = periodic_box_tail(times[1:], diffusion.value, nu.value, scene.box.lengths, scene.n_particles)
for lag in (10, 30, 60, 100):
    print(f"t = {times[lag]:4.1f} ps: C/C0 = {c[lag]: .2e} ± {error[lag]:.1e}, predicted tail {predicted[lag - 1]:.2e}")
