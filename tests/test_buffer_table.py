"""The tabulated buffer force: linear interpolation of its table, only inside the buffers, updatable."""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import build_model
from conftest import make_scene


def buffer_forces(model, context):
    state = context.getState(getForces=True, getPositions=True, getEnergy=True, groups={7})
    return (state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer),
            state.getPositions(asNumpy=True).value_in_unit(unit.nanometer),
            state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole))


@pytest.fixture
def model_and_context():
    scene = make_scene()
    model = build_model(scene)
    model.buffer_force.force.setForceGroup(7)
    context = openmm.Context(model.system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))
    rng = np.random.default_rng(5)
    context.setPositions(rng.uniform(size=(scene.n_particles, 3)) * scene.box.lengths * unit.nanometer)
    return scene, model, context


def test_force_is_the_interpolated_table_inside_the_buffer_only(model_and_context):
    scene, model, context = model_and_context
    x = np.linspace(0, scene.box.lengths[0], 37)
    table = 5.0 * np.sin(2 * np.pi * x / scene.box.lengths[0]) + 1.0
    model.buffer_force.set_table(x * unit.nanometer, table * unit.kilojoule_per_mole / unit.nanometer, context)
    forces, positions, _ = buffer_forces(model, context)
    inside = scene.geometry.in_buffer(positions, scene.box.lengths)
    assert 50 < inside.sum() < len(inside) - 50
    expected_x = np.interp(positions[:, 0], x, table)  # the internal grid is finer; F is piecewise linear in x
    grid_x = model.buffer_force.grid
    exact = np.interp(positions[:, 0], grid_x, np.interp(grid_x, x, table))
    assert np.abs(forces[inside, 0] - exact[inside]).max() < 1e-12 * np.abs(table).max()
    assert np.abs(forces[inside, 0] - expected_x[inside]).max() < 0.01  # resampling error, h = 0.0044 nm
    assert np.all(forces[~inside] == 0.0)
    assert np.all(forces[:, 1:] == 0.0)


def test_energy_is_minus_the_integral_of_the_force(model_and_context):
    """Move one particle a little inside the buffer: ΔU = −∫F dx (trapezoid over the linear table is exact)."""
    scene, model, context = model_and_context
    x = np.linspace(0, scene.box.lengths[0], 200)
    table = np.cos(3 * x)
    model.buffer_force.set_table(x, table, context)  # bare numbers: nm and kJ/(mol nm)
    _, positions, energy0 = buffer_forces(model, context)
    start = scene.geometry.center + 0.5 * scene.geometry.atomistic_width + 0.1
    moved = positions.copy()
    moved[0] = [start, 1.0, 1.0]
    context.setPositions(moved * unit.nanometer)
    _, _, energy1 = buffer_forces(model, context)
    moved[0, 0] = start + 0.5
    context.setPositions(moved * unit.nanometer)
    _, _, energy2 = buffer_forces(model, context)
    path = np.linspace(start, start + 0.5, 20001)
    work = np.trapezoid(model.buffer_force.force_on(path), path)
    assert energy2 - energy1 == pytest.approx(-work, abs=1e-7)


def test_table_units_and_errors(model_and_context):
    scene, model, context = model_and_context
    x = np.linspace(0, 4.9, 10)
    with pytest.raises(TypeError, match="force_x"):
        model.buffer_force.set_table(x * unit.nanometer, np.ones(10) * unit.kelvin)
    with pytest.raises(ValueError, match="force_x"):
        model.buffer_force.set_table(x, np.ones(9))
    # kcal/(mol Å) is converted: 1 kcal/(mol Å) = 41.84 kJ/(mol nm).
    model.buffer_force.set_table(x * unit.nanometer, np.ones(10) * unit.kilocalorie_per_mole / unit.angstrom, context)
    forces, positions, _ = buffer_forces(model, context)
    inside = scene.geometry.in_buffer(positions, scene.box.lengths)
    assert np.allclose(forces[inside, 0], 41.84, rtol=1e-12)


def test_no_buffer_no_force():
    assert build_model(make_scene(buffer_width=0.0)).buffer_force is None
