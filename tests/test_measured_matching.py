"""The model of the measured MPC D and the ``match --measured`` search (issue 14, item 3).

No MPC runs here: the search is driven by a stand-in measurement whose D and η follow the model
with known "true" parameters, so every expected number is computed, not measured.
"""

import json

import numpy as np
import pytest
from openmm import unit

from openmm_mpc._units import BOLTZMANN, PASCAL_SECOND_PER_MD_VISCOSITY
from openmm_mpc.transport import MatchingError, match_mpc_to_targets, srd_transport
from openmm_mpc.transport.diffusion_model import collective_diffusion, fit_radius_per_cell, measured_diffusion_model

N_ARGON = 0.8 / 0.34**3  # ρ* = 0.8 at σ = 0.34 nm (the state point of docs/validation.md §1d), nm⁻³
TARGET_D, TARGET_ETA_PA_S = 0.0056, 1.74e-4
TARGET_ETA = TARGET_ETA_PA_S / PASCAL_SECOND_PER_MD_VISCOSITY


def test_collective_term_is_the_stokes_einstein_diffusion():
    """k_B T/(6π η R) with R = 0.7 × 0.7 nm, computed in SI with openmm.unit: the MD-unit function
    must agree to rounding (1e-9), and it is about 0.0013 nm²/ps, the excess measured in §1b."""
    kT = (unit.BOLTZMANN_CONSTANT_kB * 150 * unit.kelvin).value_in_unit(unit.joule)
    radius = 0.49e-9
    si = kT / (6 * np.pi * TARGET_ETA_PA_S * radius) * 1e18 / 1e12  # m²/s → nm²/ps
    assert collective_diffusion(150.0, TARGET_ETA, 0.7, 0.7) == pytest.approx(si, rel=1e-9)
    assert 0.0012 < si < 0.0014


def test_model_limits():
    """c → ∞ is the kinetic formula exactly; the root solves D = D_k + k_B T/(6π (η + ρ_m D) c a) to
    rounding; for ν ≫ D it tends to the plain Stokes–Einstein term k_B T/(6π η c a) (within D/ν);
    the default η is the formula's."""
    a, dt, alpha, M = 0.7, 0.3, np.radians(126.5), N_ARGON * 0.7**3
    rho = M * 39.948 / a**3
    formula = srd_transport(a, dt, alpha, M, 39.948, 150.0)
    total, kinetic, collective = measured_diffusion_model(a, dt, alpha, M, 39.948, 150.0, radius_per_cell=np.inf)
    assert total == pytest.approx(formula.diffusion, rel=1e-12) and collective == pytest.approx(0.0, abs=1e-15)
    total, kinetic, collective = measured_diffusion_model(a, dt, alpha, M, 39.948, 150.0, radius_per_cell=0.7)
    assert kinetic == pytest.approx(formula.diffusion, rel=1e-12)
    eta = formula.shear_viscosity
    assert collective == pytest.approx(collective_diffusion(150.0, eta + rho * total, a, 0.7), rel=1e-10)
    plain = collective_diffusion(150.0, eta, a, 0.7)
    assert 0 < 1 - collective / plain < 1.5 * total / formula.kinematic_viscosity
    viscous = measured_diffusion_model(a, dt, alpha, M, 39.948, 150.0, shear_viscosity=1e4 * eta)[2]
    assert viscous == pytest.approx(collective_diffusion(150.0, 1e4 * eta, a), rel=1e-4)
    with pytest.raises(ValueError, match="radius_per_cell"):
        collective_diffusion(150.0, TARGET_ETA, 0.7, 0.0)


def test_fit_recovers_the_radius_factor():
    """D_measured built from the model with c = 0.62 on five sets: the fit returns 0.62 to rounding."""
    M = np.array([3.0, 4.0, 5.0, 7.0, 20.0])
    a = (M / N_ARGON) ** (1 / 3)
    dt = np.array([0.12, 0.19, 0.27, 0.30, 0.71])
    alpha = np.radians([115.0, 132.5, 152.0, 126.5, 175.0])
    eta = TARGET_ETA * np.array([0.94, 0.97, 1.0, 0.99, 1.02])
    measured, kinetic, _ = measured_diffusion_model(a, dt, alpha, M, 39.948, 150.0, shear_viscosity=eta,
                                                    radius_per_cell=0.62)
    rho = N_ARGON * 39.948
    assert fit_radius_per_cell(a, kinetic, measured, eta, 150.0, rho) == pytest.approx(0.62, rel=1e-10)
    with pytest.raises(ValueError, match="measured_diffusion"):
        fit_radius_per_cell(a, kinetic, kinetic * 0.99, eta, 150.0, rho)


def test_model_search_meets_the_model_targets():
    """With the model (c = 0.7) the free-cell search at ρ* = 0.8, 150 K reaches both targets within
    its 2%, and the D it reports is the model's; on the 11.2 × 3.5 × 3.5 nm box (only a = 0.7 nm divides
    it) the model cannot get within 2% (its best miss is D about 3% high), and the error says so."""
    matched = match_mpc_to_targets(N_ARGON, 150, 39.948, 0.01, diffusion=TARGET_D, shear_viscosity=TARGET_ETA,
                                   min_particles_per_cell=3.0, radius_per_cell=0.7)
    assert matched.relative_error <= 0.02
    assert 3.0 <= matched.particles_per_cell <= 20.0
    model = measured_diffusion_model(matched.cell_size, matched.collision_time, matched.rotation_angle,
                                     matched.particles_per_cell, 39.948, 150.0, radius_per_cell=0.7)[0]
    assert matched.diffusion == pytest.approx(model, rel=1e-9)
    assert matched.kinetic_diffusion < matched.diffusion
    with pytest.raises(MatchingError, match="tolerance"):
        match_mpc_to_targets(N_ARGON, 150, 39.948, 0.01, diffusion=TARGET_D, shear_viscosity=TARGET_ETA,
                             box_lengths=(11.2, 3.5, 3.5), min_particles_per_cell=3.0, radius_per_cell=0.7)


def earlier_default_scene():
    """The scene the search was designed on (docs/validation.md §1d, the default until issue 14):
    ρ* = 0.8, 150 K in an 11.2 × 3.5 × 3.5 nm box, which only a = 0.7 nm divides with 3–20 particles per cell."""
    import openmm_mpc

    collision = openmm_mpc.SRDCollision(0.7, 30, 126.5 * unit.degree, openmm_mpc.MBSThermostat(150.0, buffer_cells=True))
    return openmm_mpc.Scene.default().replace(state=openmm_mpc.StatePoint(150.0, N_ARGON),
                                              box=openmm_mpc.PeriodicBox(11.2, 3.5, 3.5), collision=collision)


def stand_in(radius_per_cell, viscosity_ratio, calls=None):
    """A 'measurement' following the model with the given true c and η / η_formula (no run)."""
    from openmm_mpc.transport.campaigns.confirm import MeasuredTransport

    def measure(candidate):
        collision = candidate.collision
        a, dt, alpha = collision.cell_size, collision.collision_interval * candidate.run.time_step, collision.rotation_angle
        M = candidate.state.number_density * a**3
        temperature = candidate.state.temperature
        eta = viscosity_ratio * srd_transport(a, dt, alpha, M, 39.948, temperature).shear_viscosity
        diffusion = measured_diffusion_model(a, dt, alpha, M, 39.948, temperature, shear_viscosity=eta,
                                             radius_per_cell=radius_per_cell)[0]
        if calls is not None:
            calls.append(candidate)
        return MeasuredTransport(diffusion, 1e-5, diffusion, eta, 0.01 * eta, 10 * a, 1000)
    return measure


def test_measured_search_corrects_the_model_from_its_runs():
    """True c = 0.60 and η = 0.95 η_formula, the search starting from c = 0.7 and η_formula: the first
    run misses (η −5%); the second search uses exactly c = 0.60 and the ratio 0.95 learned from it
    and lands within 3% on both (the model is then exact, so within the matcher's grid)."""
    from openmm_mpc.transport.campaigns.confirm import match_mpc_to_measured

    scene = earlier_default_scene()
    calls = []
    matched, measured, history = match_mpc_to_measured(scene, TARGET_D, TARGET_ETA, measure=stand_in(0.6, 0.95, calls),
                                                       box_lengths=None, min_particles_per_cell=3.0)
    assert len(history) == 2 == len(calls)
    assert abs(history[0]["eta_measured_miss"]) > 0.03
    assert history[1]["radius_per_cell"] == pytest.approx(0.6, rel=1e-9)
    assert history[1]["viscosity_over_formula"] == pytest.approx(0.95, rel=1e-9)
    assert abs(measured.diffusion / TARGET_D - 1) <= 0.03 and abs(measured.shear_viscosity / TARGET_ETA - 1) <= 0.03
    # Every measured candidate has whole cells along each edge.
    for candidate in calls:
        cells = np.array(candidate.box.lengths) / candidate.collision.cell_size
        assert np.allclose(cells, np.round(cells), atol=1e-6)


def test_measured_search_keeps_the_closest_set_when_out_of_reach():
    """On the 11.2 × 3.5 × 3.5 nm box only a = 0.7 nm divides it; with the true c = 0.6 (a larger
    collective D) no (Δt, α) gets both within 3%: the search raises NotMatched holding the run of
    smallest miss."""
    from openmm_mpc.transport.campaigns.confirm import NotMatched, match_mpc_to_measured

    scene = earlier_default_scene()
    with pytest.raises(NotMatched, match="measured_tolerance") as raised:
        match_mpc_to_measured(scene, TARGET_D, TARGET_ETA, measure=stand_in(0.6, 1.0), min_particles_per_cell=3.0)
    matched, measured, history = raised.value.closest
    misses = [max(abs(row["D_measured_miss"]), abs(row["eta_measured_miss"])) for row in history]
    assert len(history) == 3 and matched.cell_size == pytest.approx(0.7)
    assert max(abs(measured.diffusion / TARGET_D - 1), abs(measured.shear_viscosity / TARGET_ETA - 1)) == \
        pytest.approx(min(misses), rel=1e-12)
    assert min(misses) > 0.03


def test_cli_match_measured(monkeypatch, capsys, tmp_path):
    """`match --measured` prints the measured D and η with errors and tolerance flags; out of reach it
    prints the closest set and exits 4 with one line; bad input is exit 2 with one line."""
    from openmm_mpc import Scene
    from openmm_mpc.cli import main
    from openmm_mpc.transport.campaigns import confirm

    monkeypatch.setattr(confirm, "measure_mpc_transport", stand_in(0.7, 1.0))
    out = tmp_path / "matched.toml"
    assert main(["match", "--measured", "--json", "--free-cell-size", "--write-scene", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["D_within_tolerance"] and data["eta_within_tolerance"]
    assert abs(data["D_nm2_per_ps"] / TARGET_D - 1) <= 0.03 and abs(data["eta_Pa_s"] / TARGET_ETA_PA_S - 1) <= 0.03
    assert data["D_measured_error"] == 1e-5 and data["eta_measured_error_Pa_s"] == pytest.approx(0.01 * data["eta_Pa_s"])
    assert Scene.from_toml(out).collision.collision_interval == data["collision_interval_steps"]

    monkeypatch.setattr(confirm, "measure_mpc_transport", stand_in(0.6, 1.0))
    earlier = tmp_path / "earlier_default.toml"
    earlier_default_scene().to_toml(str(earlier))
    assert main(["match", "--measured", "--config", str(earlier)]) == 4
    captured = capsys.readouterr()
    assert "D_within_tolerance" in captured.out
    error_lines = [line for line in captured.err.splitlines() if line.startswith("openmm-mpc: error")]
    assert len(error_lines) == 1 and "measured_tolerance" in error_lines[0]

    assert main(["match", "--measured", "--measured-tolerance", "-0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "measured_tolerance" in err[0]
