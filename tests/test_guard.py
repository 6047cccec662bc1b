"""The stability guard: a blow-up is reported early, with step, particle, region and cause."""

import numpy as np
import pytest
from openmm import unit

from openmm_mpc import build_model
from openmm_mpc.run.guard import InstabilityError, StabilityGuard
from conftest import make_scene


def test_guard_accepts_a_healthy_state_and_names_a_fast_particle():
    scene = make_scene()
    model = build_model(scene)
    guard = StabilityGuard(model)
    positions = model.positions.value_in_unit(unit.nanometer)
    velocities = model.velocities.value_in_unit(unit.nanometer / unit.picosecond)
    guard.check(0, positions, velocities)  # a Maxwell–Boltzmann state passes
    fast = velocities.copy()
    lj_particle = int(np.argmin(np.abs(positions[:, 0] - scene.geometry.center)))
    fast[lj_particle] = [40.0, 0.0, 0.0]  # ~200 thermal speeds
    with pytest.raises(InstabilityError, match=rf"particle {lj_particle} in the LJ region.*speed"):
        guard.check(500, positions, fast)
    broken = positions.copy()
    broken[3, 1] = np.nan
    with pytest.raises(InstabilityError, match="step 7: particle 3.*non-finite.*time step"):
        guard.check(7, broken, velocities)
    with pytest.raises(InstabilityError, match="kinetic temperature"):
        guard.check(9, positions, velocities * 3.0)
    # A uniform flow of 3 nm/ps (17 thermal speeds, 1.3e4 K if counted as heat) is not a blow-up.
    guard.check(11, positions, velocities + np.array([3.0, 0.0, 0.0]))
    with pytest.raises(InstabilityError, match="speed"):
        guard.check(13, positions, fast + np.array([3.0, 0.0, 0.0]))


def test_guard_temperature_is_relative_to_the_local_flow():
    """Counter-flowing slices, u_x = ±1.0 nm/ps (5.7 thermal speeds) in alternate 0.7 nm cell layers
    along x (about 5,000 K if counted as heat in the centre-of-mass frame), are not heat: the
    temperature relative to the cells' mean velocities recovers the sampled T to within its noise
    (about 1/√(3N) ≈ 2% here, so 5%); real heating on top of the flow is still caught. (A flow that
    varies inside a cell leaves a residual of about (a ∂u/∂x)²/12 per unit mass.)"""
    from openmm_mpc._units import kinetic_temperature

    scene = make_scene()
    model = build_model(scene)
    guard = StabilityGuard(model)
    positions = model.positions.value_in_unit(unit.nanometer)
    velocities = model.velocities.value_in_unit(unit.nanometer / unit.picosecond)
    sampled = kinetic_temperature(velocities, model.masses)
    assert guard.local_temperature(positions, velocities) == pytest.approx(sampled, rel=0.05)
    layer = (np.mod(positions[:, 0], scene.box.lengths[0]) // 0.7).astype(int)
    flow = velocities.copy()
    flow[:, 0] += np.where(layer % 2 == 0, 1.0, -1.0)
    assert kinetic_temperature(flow - flow.mean(0), model.masses) > 10 * scene.state.temperature
    assert guard.local_temperature(positions, flow) == pytest.approx(sampled, rel=0.05)
    guard.check(15, positions, flow)
    hot = flow + (velocities - velocities.mean(0)) * 0.6  # thermal part × 1.6: about 2.6 T
    with pytest.raises(InstabilityError, match="relative to the local flow"):
        guard.check(17, positions, hot)
