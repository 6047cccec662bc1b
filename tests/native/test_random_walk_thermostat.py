"""The random walk in w held at T by the cell thermostat's passes (issue 14, item 5).

A jump of w does work on the interpolated pairs, and the seed's walk (step 0.1 every 10 MD steps)
heats the default fluid by about 90 K/ps between thermostat events (validation/random_walk_heating.py).
In per-particle mode every cell with 0 < w_cm < 1 counts as a buffer cell, so ``buffer_cells=True``
with a pass at every MD step between collisions rescales nearly every cell at every step.

Numbers behind the tolerances (4.2 nm box, 1,508 particles, measured with the same script at the
earlier default, 150 K, 30 steps per collision): with a pass every step the mean T over 30 ps is
150.49 ± 0.09 K (+0.33%; the spread of 0.3 ps means is 0.85 K), without passes 171 K (+14%). With
the default fluid now (154 K, 28 steps, α = 160.8°, in 0.7 nm cells: 1,489 particles) this test's
own samples gave 154.75 K (+0.49%, halves 0.1 K apart) and 172.6 K (+12%). The test samples 15 ps (50 collision periods), so the error
of its mean is about 0.85 K / √50 = 0.12 K, and the band is the issue's target, 1% (1.5 K): the
measured offset plus eight errors. The unthermostatted walk must leave the band by far (> 5%),
so the band tells the two apart.
"""

import numpy as np
import pytest
from openmm import unit

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

import openmm_mpc  # noqa: E402
from openmm_mpc import PeriodicBox, RandomWalkIdentity, SlabGeometry  # noqa: E402
from openmm_mpc._units import kinetic_temperature  # noqa: E402
from conftest import default_fluid_in_box  # noqa: E402

VELOCITY = unit.nanometer / unit.picosecond
WALK = RandomWalkIdentity(0.1, update_interval=10)


def walk_scene(passes):
    scene = default_fluid_in_box(PeriodicBox(4.2, 4.2, 4.2), geometry=SlabGeometry(0.0, 0.0))  # 6³ cells of 0.7 nm
    thermostat = scene.collision.thermostat.replace(buffer_cells=True, passes_between_collisions=passes)
    return scene.replace(identity=WALK, collision=scene.collision.replace(thermostat=thermostat), seed=5,
                         execution=scene.execution.replace(threads=1))


def sampled_temperatures(scene, equilibration=1500, samples=1500, every=1):
    """Kinetic temperatures (K, centre-of-mass motion removed) at ``samples`` steps after ``equilibration``,
    and the total momentum (amu nm/ps) at the first and last sample."""
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    simulation.step(equilibration)
    masses = model.masses[:, None]
    temperatures, momenta = [], []
    for _ in range(samples):
        simulation.step(every)
        velocities = simulation.context.getState(getVelocities=True).getVelocities(asNumpy=True).value_in_unit(VELOCITY)
        momenta.append(np.sum(masses * velocities, axis=0))
        temperatures.append(kinetic_temperature(velocities - velocities.mean(0), model.masses))
    return np.array(temperatures), momenta[0], momenta[-1], model


def test_random_walk_with_a_pass_every_step_stays_within_one_percent_of_T_and_conserves_momentum():
    scene = walk_scene(passes=openmm_mpc.Scene.default().collision.collision_interval - 1)
    temperatures, first, last, model = sampled_temperatures(scene)
    t0 = scene.state.temperature
    assert abs(temperatures.mean() / t0 - 1) < 0.01, temperatures.mean()
    # No drift: the two halves agree to well within the band (each half's error ≈ 0.17 K).
    half = len(temperatures) // 2
    assert abs(temperatures[:half].mean() - temperatures[half:].mean()) < 0.005 * t0
    # The passes rescale relative velocities cell by cell: total momentum is conserved to rounding.
    thermal = np.sqrt(model.masses.sum() * scene.lennard_jones.mass * scene.kT)
    assert np.linalg.norm(last - first) / thermal < 1e-8


def test_random_walk_without_passes_runs_hot_beyond_the_band():
    scene = walk_scene(passes=0)
    temperatures, _, _, _ = sampled_temperatures(scene, equilibration=1500, samples=300, every=5)
    assert temperatures.mean() > 1.05 * scene.state.temperature, temperatures.mean()
