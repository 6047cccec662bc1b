"""Reference backend LJ: forces are exactly w_i w_j f_ij, with no ∇w term."""

import numpy as np
import openmm
import pytest
from openmm import unit

from lj_reference import weighted_lj_pair_sum
from openmm_mpc import ConstantIdentity, build_model
from conftest import make_scene


def forces_of(model, positions, platform="Reference", groups=None):
    integrator = openmm.VerletIntegrator(0.001)
    context = openmm.Context(model.system, integrator, openmm.Platform.getPlatformByName(platform))
    context.setPositions(positions * unit.nanometer)
    kwargs = {} if groups is None else {"groups": groups}
    state = context.getState(getForces=True, getEnergy=True, **kwargs)
    return (state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer),
            state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole))


def straddling_positions(scene, rng):
    """Random positions at liquid-like spacing plus pairs straddling the periodic x boundary and the buffer edges."""
    positions = scene.box.lengths * rng.uniform(size=(scene.n_particles, 3))
    half = 0.5 * scene.geometry.atomistic_width
    center = scene.geometry.center
    edges = [0.01, scene.box.lengths[0] - 0.01, center - half, center + half,
             center - half - scene.geometry.buffer_width, center + half + scene.geometry.buffer_width]
    positions[:len(edges), 0] = edges
    positions[len(edges):2 * len(edges), 0] = np.array(edges) + 0.3
    positions[len(edges):2 * len(edges), 1:] = positions[:len(edges), 1:] + 0.05
    return positions


def test_forces_equal_numpy_pair_sum_on_reference():
    scene = make_scene()
    model = build_model(scene)
    rng = np.random.default_rng(0)
    positions = straddling_positions(scene, rng)
    weights = scene.geometry.switching_weight(positions, scene.box.lengths)
    assert 0.2 < np.mean((weights > 0) & (weights < 1)) < 0.8
    for index, weight in enumerate(weights):
        model.lj_force.setParticleParameters(index, [weight])
    model.lj_force.setForceGroup(1)
    forces, energy = forces_of(model, positions, groups={1})
    expected, expected_energy, _ = weighted_lj_pair_sum(positions, weights, np.array(scene.box.lengths),
                                                     scene.lennard_jones)
    # Random positions overlap: some pairs sit below the cap, exercising that branch as well.
    assert np.abs(forces - expected).max() <= 1e-9 * np.abs(expected).max()
    assert energy == pytest.approx(expected_energy, rel=1e-9)
    mpc = weights == 0
    assert mpc.sum() > 50 and np.all(forces[mpc] == 0.0)


def test_no_gradient_of_w_term():
    """A lone pair across the buffer: the force is ±w_i w_j f^LJ along the pair axis, equal and opposite."""
    scene = make_scene()
    model = build_model(scene)
    positions = np.full((scene.n_particles, 3), 0.0)
    # Put everyone far apart on a lattice in the MPC region, and one pair in the buffer.
    lattice = np.stack(np.meshgrid(np.arange(3), np.arange(3), np.arange(3), indexing="ij"), -1).reshape(-1, 3)
    positions[:] = 0.0
    positions[:27] = lattice * 0.7
    positions[27:] = positions[:27].mean(0)  # all the others coincide far away, w = 0
    x0 = scene.geometry.center + 0.5 * scene.geometry.atomistic_width + 0.3
    pair = np.array([[x0, 1.0, 1.0], [x0 + 0.37, 1.0, 1.0]])
    positions[-2:] = pair
    positions[:-2, 0] = 0.0
    weights = scene.geometry.switching_weight(positions, scene.box.lengths)
    assert 0 < weights[-2] < 1 and weights[-1] < weights[-2]
    for index, weight in enumerate(weights):
        model.lj_force.setParticleParameters(index, [weight])
    forces, _ = forces_of(model, positions)
    lj = scene.lennard_jones
    s6 = (lj.sigma / 0.37) ** 6
    magnitude = weights[-1] * weights[-2] * 24 * lj.epsilon * (2 * s6 * s6 - s6) / 0.37
    assert forces[-1, 0] == pytest.approx(magnitude, rel=1e-10)
    assert forces[-2, 0] == pytest.approx(-magnitude, rel=1e-10)
    assert np.abs(forces[-2:, 1:]).max() < 1e-10 * magnitude


def test_cpu_platform_agrees():
    scene = make_scene(identity=ConstantIdentity(0.5))
    model = build_model(scene)
    positions = model.positions.value_in_unit(unit.nanometer)
    reference, _ = forces_of(model, positions, "Reference")
    cpu, _ = forces_of(model, positions, "CPU")
    _, _, pair_scale = weighted_lj_pair_sum(positions, np.full(len(positions), 0.5), np.array(scene.box.lengths),
                                            scene.lennard_jones)
    assert np.allclose(reference, weighted_lj_pair_sum(positions, np.full(len(positions), 0.5),
                                                       np.array(scene.box.lengths), scene.lennard_jones)[0], rtol=0, atol=1e-9)
    # CPU sums pair forces in single precision (ε = 6e-8) over ~50 neighbours: the error of a
    # particle's force is bounded by ~1e-5 of the sum of the magnitudes of its pair forces.
    assert np.all(np.abs(cpu - reference).max(axis=1) <= 1e-5 * pair_scale)
