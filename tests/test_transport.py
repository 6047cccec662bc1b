"""Transport: SRD formulas, estimators on synthetic data with known answers, matching."""

import numpy as np
import pytest
from openmm import unit

from openmm_mpc._units import BOLTZMANN, PASCAL_SECOND_PER_MD_VISCOSITY
from openmm_mpc.transport import MatchingError, match_mpc_to_targets, srd_transport
from openmm_mpc.transport.estimators import (einstein_diffusion, green_kubo_diffusion, green_kubo_viscosity,
                                             shear_wave_rate, transverse_current_viscosity, yeh_hummer_correction)

N_ARGON = 0.8 / 0.34**3


def textbook_srd(a, dt, alpha, M, m, kT, fluctuations=True):
    """Gompper, Ihle, Kroll, Winkler, Adv. Polym. Sci. 221 (2009), Table 1 (3D, random axis), written
    out here independently of openmm_mpc.transport.analytic: D, ν_kin, ν_col and η = (M m/a³) ν."""
    effective = M - 1 + np.exp(-M) if fluctuations else M - 1
    D = kT * dt / (2 * m) * (3 * M / (effective * (1 - np.cos(alpha))) - 1)
    nu_kin = kT * dt / (2 * m) * (5 * M / (effective * (2 - np.cos(alpha) - np.cos(2 * alpha))) - 1)
    nu_col = a**2 / (18 * dt) * (1 - np.cos(alpha)) * effective / M
    return D, nu_kin, nu_col, M * m / a**3 * (nu_kin + nu_col)


def test_srd_values_of_physics_notes():
    """docs/theory.md §6.2: with M = 7 (a ≈ 0.70 nm) a collision time Δt ≈ 0.30 ps and α ≈ 126.5° meet
    D = 0.0056 nm²/ps and η = 1.74e-4 Pa s. Solved here for (Δt, α) from the textbook formulas, not
    taken from the matcher: the solution must be the notes' (Δt to their two digits, α to ±0.5°), and
    srd_transport at it must give the targets to the solver's precision (1e-9)."""
    from scipy.optimize import fsolve

    a = (7 / N_ARGON) ** (1 / 3)
    kT, m = BOLTZMANN * 150, 39.948
    eta_target = 1.74e-4 / PASCAL_SECOND_PER_MD_VISCOSITY  # 104.8 amu/(nm ps)
    residual = lambda p: [textbook_srd(a, p[0], p[1], 7, m, kT)[0] / 0.0056 - 1,
                          textbook_srd(a, p[0], p[1], 7, m, kT)[3] / eta_target - 1]
    (dt, alpha), info, converged, _ = fsolve(residual, [0.25, np.radians(110)], full_output=True, xtol=1e-13)
    assert converged == 1 and np.max(np.abs(info["fvec"])) < 1e-11
    assert dt == pytest.approx(0.30, abs=0.005) and np.degrees(alpha) == pytest.approx(126.5, abs=0.5)
    result = srd_transport(a * unit.nanometer, dt * unit.picosecond, alpha * unit.radian, 7, 39.948, 150)
    assert result.diffusion == pytest.approx(0.0056, rel=1e-9)
    assert result.shear_viscosity == pytest.approx(eta_target, rel=1e-9)
    assert result.shear_viscosity_pascal_second == pytest.approx(1.74e-4, rel=1e-9)
    assert result.schmidt_number == pytest.approx(result.kinematic_viscosity / result.diffusion, rel=1e-12)
    assert result.mean_free_path == pytest.approx(dt * np.sqrt(kT / m), rel=1e-12)


def test_srd_closed_forms_by_hand():
    """α = 130°, where a sign error in cos α or cos 2α shows (at 90° cos α = 0 and cos 2α = −1 hide
    both). Reduced units (a = m = k_B T = 1 via T = 1/k_B), M = 10, Δt = 0.1, no fluctuations. By hand:
    cos 130° = −sin 40° = −0.6427876097, cos 260° = −cos 80° = −0.1736481777, so 1 − cos α = 1.6427876097,
    2 − cos α − cos 2α = 2.8164357874, and
    D = Δt/2 (3M/((M−1)(1 − cos α)) − 1) = 0.05 (30/14.7850884873 − 1) = 0.0514534...,
    ν_kin = Δt/2 (5M/((M−1)(2 − cos α − cos 2α)) − 1) = 0.05 (50/25.3479220866 − 1),
    ν_col = a²/(18 Δt) (1 − cos α)(M−1)/M = 1.6427876097 · 0.9 / 1.8.
    The literals carry 10 digits: 1e-9 relative covers them (the D bracket amplifies by ~2)."""
    M, dt = 10.0, 0.1
    one_minus_cos, two_minus_cos_cos2 = 1 + 0.6427876097, 2 + 0.6427876097 + 0.1736481777
    result = srd_transport(1.0, dt, 130 * unit.degree, M, 1.0, 1.0 / BOLTZMANN, fluctuations=False)
    assert result.diffusion == pytest.approx(0.05 * (30 / (9 * one_minus_cos) - 1), rel=1e-9)
    assert result.kinematic_viscosity_kinetic == pytest.approx(0.05 * (50 / (9 * two_minus_cos_cos2) - 1), rel=1e-9)
    assert result.kinematic_viscosity_collisional == pytest.approx(one_minus_cos * 0.9 / 1.8, rel=1e-9)
    assert result.shear_viscosity == pytest.approx(M * result.kinematic_viscosity, rel=1e-12)
    # With the fluctuation terms (M − 1 → M − 1 + e^−M), M = 3: e^−3 = 0.0497870684.
    fluctuating = srd_transport(1.0, dt, 130 * unit.degree, 3.0, 1.0, 1.0 / BOLTZMANN)
    effective = 2.0497870684
    assert fluctuating.diffusion == pytest.approx(0.05 * (9 / (effective * one_minus_cos) - 1), rel=1e-9)
    assert fluctuating.kinematic_viscosity_kinetic == pytest.approx(
        0.05 * (15 / (effective * two_minus_cos_cos2) - 1), rel=1e-9)
    assert fluctuating.kinematic_viscosity_collisional == pytest.approx(
        one_minus_cos * effective / 3 / 1.8, rel=1e-9)


def test_fluctuation_terms_vanish_for_large_m():
    for M, tolerance in ((5, 0.02), (20, 1e-8), (40, 1e-16)):
        with_terms = srd_transport(0.7, 0.3, 2.2, M, 39.948, 150)
        without = srd_transport(0.7, 0.3, 2.2, M, 39.948, 150, fluctuations=False)
        assert abs(with_terms.shear_viscosity / without.shear_viscosity - 1) <= tolerance
    assert srd_transport(0.7, 0.3, 2.2, 5, 39.948, 150).diffusion != srd_transport(
        0.7, 0.3, 2.2, 5, 39.948, 150, fluctuations=False).diffusion


def ornstein_uhlenbeck(n_steps, n_series, dt, tau, variance, rng):
    """Exact AR(1) discretisation of an OU process: ⟨x(0)x(t)⟩ = variance · exp(−t/τ)."""
    decay = np.exp(-dt / tau)
    noise = rng.normal(size=(n_steps,) + n_series) * np.sqrt(variance * (1 - decay**2))
    series = np.empty((n_steps,) + n_series)
    series[0] = rng.normal(size=n_series) * np.sqrt(variance)
    for step in range(1, n_steps):
        series[step] = decay * series[step - 1] + noise[step]
    return series


def test_green_kubo_and_einstein_diffusion_of_ou_velocities():
    rng = np.random.default_rng(0)
    dt, tau, variance = 0.05, 0.4, 0.3
    velocities = ornstein_uhlenbeck(20000, (100, 3), dt, tau, variance, rng)
    exact = variance * tau  # ∫ variance e^(−t/τ) dt
    # Green–Kubo up to 12 τ (truncation e^-12 negligible); trapezoid bias (dt/τ)²/12 = 1.3e-3.
    gk = green_kubo_diffusion(velocities, dt, max_lag=96, n_blocks=5)
    assert abs(gk.value - exact) < 4 * gk.error + 2e-3 * exact
    assert gk.error < 0.03 * exact
    positions = np.concatenate([np.zeros((1, 100, 3)), np.cumsum(velocities[:-1] * dt, axis=0)])
    # MSD slope at lags ≫ τ: D (the intercept absorbs the ballistic start).
    einstein = einstein_diffusion(positions, dt, fit_start=100, fit_end=300, n_blocks=5)
    assert abs(einstein.value - exact) < 4 * einstein.error + 0.02 * exact


def test_green_kubo_viscosity_of_ou_stress():
    """With σ_xy an OU process of variance s² and time τ, η = V s² τ / (k_B T)."""
    rng = np.random.default_rng(1)
    dt, tau, variance, volume, temperature = 0.01, 0.1, 2.0, 100.0, 150.0
    stress = ornstein_uhlenbeck(100000, (3,), dt, tau, variance, rng)
    estimate = green_kubo_viscosity(stress, dt, volume, temperature, max_lag=120, n_blocks=5)
    exact = volume * variance * tau / (BOLTZMANN * temperature)
    assert abs(estimate.value - exact) < 4 * estimate.error + 2e-3 * exact
    assert estimate.error < 0.05 * exact


def test_transverse_current_viscosity_recovers_the_decay_rate():
    """Velocities u_y = A(t) cos(k x) with A an OU process of rate ν k²: the estimator returns ν."""
    rng = np.random.default_rng(2)
    box = np.array([4.0, 2.0, 2.0])
    k = 2 * np.pi / box[0]
    nu = 0.13
    n, frames, dt = 400, 6000, 0.05
    positions = np.broadcast_to(rng.uniform(size=(n, 3)) * box, (frames, n, 3))
    amplitude = ornstein_uhlenbeck(frames, (2,), dt, 1 / (nu * k**2), 1.0, rng)
    velocities = np.zeros((frames, n, 3))
    velocities[:, :, 1] = amplitude[:, :1] * np.cos(k * positions[0, :, 0])
    velocities[:, :, 2] = amplitude[:, 1:] * np.cos(k * positions[0, :, 0])
    estimate = transverse_current_viscosity(positions, velocities, np.ones(n), box, dt, max_lag=80)
    assert abs(estimate.value - nu) < 4 * estimate.error + 0.02 * nu
    assert estimate.error < 0.1 * nu


def test_shear_wave_rate_and_yeh_hummer():
    times = np.linspace(0, 5, 50)
    rate, error = shear_wave_rate(times, 2.0 * np.exp(-0.7 * times))
    assert rate == pytest.approx(0.7, rel=1e-12) and error < 1e-12
    # Water-like numbers in SI: ξ k_B T / (6π η L), T = 300 K, η = 1e-3 Pa s, L = 3 nm,
    # = 2.837297 · 1.380649e-23 · 300 / (6π · 1e-3 · 3e-9) m²/s = 2.0782e-10 m²/s = 2.0782e-4 nm²/ps.
    si = 2.837297 * 1.380649e-23 * 300 / (6 * np.pi * 1e-3 * 3e-9) * 1e18 / 1e12
    eta = 1e-3 / PASCAL_SECOND_PER_MD_VISCOSITY
    assert yeh_hummer_correction(300, eta, 3.0) == pytest.approx(si, rel=1e-6)


def test_matching_round_trip():
    """Parameters → analytic D, η → matching (same box, same time step) → the same D and η."""
    box = [11.2, 3.5, 3.5]
    truth = srd_transport(0.7, 0.25, 110 * unit.degree, N_ARGON * 0.343, 39.948, 150)
    matched = match_mpc_to_targets(N_ARGON, 150, 39.948, 0.01, diffusion=truth.diffusion,
                                   shear_viscosity=truth.shear_viscosity, box_lengths=box, tolerance=1e-3)
    assert matched.cell_size == pytest.approx(0.7)
    assert matched.diffusion == pytest.approx(truth.diffusion, rel=1e-3)
    assert matched.shear_viscosity == pytest.approx(truth.shear_viscosity, rel=1e-3)
    assert matched.collision_interval == 25 and np.degrees(matched.rotation_angle) == pytest.approx(110, abs=0.5)


def test_matching_seed_targets_within_two_percent():
    matched = match_mpc_to_targets(N_ARGON * unit.nanometer**-3, 150 * unit.kelvin, 39.948 * unit.amu,
                                   10 * unit.femtosecond, box_lengths=[11.2, 3.5, 3.5])
    data = matched.to_json()
    assert abs(data["D_nm2_per_ps"] / 0.0056 - 1) < 0.02 and abs(data["eta_Pa_s"] / 1.74e-4 - 1) < 0.02
    assert data["particles_per_cell"] >= 5
    assert data["collision_time_ps"] == pytest.approx(0.01 * data["collision_interval_steps"])


def test_infeasible_targets_raise_and_name_the_constraint():
    with pytest.raises(MatchingError, match="particles_per_cell"):
        match_mpc_to_targets(N_ARGON, 150, 39.948, 0.01, min_particles_per_cell=15)
    with pytest.raises(MatchingError, match="box_lengths"):
        match_mpc_to_targets(N_ARGON, 150, 39.948, 0.01, box_lengths=[1.0, 1.0, 1.3])


def test_default_scene_uses_the_matched_parameters():
    """The default's MPC set is the one ``match --measured --free-cell-size`` confirmed at its state
    point (docs/validation.md §3d). Without runs, the model of the measured D with the c = 0.681 fitted
    to the eight validation sets of §1d (within 0.9% of each measured D) and the SRD η formula (within
    1.5% of the measured η for M >= 5 at λ/a <= 0.13) must put it within the search's 2% of both
    targets; and its cells divide the box."""
    from openmm_mpc import Scene
    from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY
    from openmm_mpc.transport.diffusion_model import measured_diffusion_model

    scene = Scene.default()
    collision = scene.collision
    per_cell = scene.n_particles / np.prod(scene.cells_per_edge)
    interval = collision.collision_interval * scene.run.time_step
    formula = srd_transport(collision.cell_size, interval, collision.rotation_angle, per_cell,
                            scene.lennard_jones.mass, scene.state.temperature)
    diffusion = measured_diffusion_model(collision.cell_size, interval, collision.rotation_angle, per_cell,
                                         scene.lennard_jones.mass, scene.state.temperature,
                                         shear_viscosity=formula.shear_viscosity, radius_per_cell=0.681)[0]
    assert abs(diffusion / 0.0056 - 1) < 0.02
    assert abs(formula.shear_viscosity * PASCAL_SECOND_PER_MD_VISCOSITY / 1.74e-4 - 1) < 0.02
    assert 3.0 <= per_cell <= 20.0
    assert np.allclose(np.array(scene.box.lengths) / collision.cell_size, scene.cells_per_edge, rtol=1e-12)


def test_cli_match_json_has_the_documented_keys(capsys, tmp_path):
    import json
    from openmm_mpc import Scene
    from openmm_mpc.cli import main
    out = tmp_path / "matched.toml"
    assert main(["match", "--json", "--write-scene", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("cell_size_nm", "particles_per_cell", "collision_interval_steps", "collision_time_ps",
                "rotation_angle_deg", "D_nm2_per_ps", "eta_Pa_s", "target_D_nm2_per_ps", "target_eta_Pa_s",
                "schmidt_number", "temperature_K", "mass_amu"):
        assert key in data, key
    scene = Scene.from_toml(out)
    assert scene.collision.collision_interval == data["collision_interval_steps"]
    assert np.degrees(scene.collision.rotation_angle) == pytest.approx(data["rotation_angle_deg"])
    assert main(["match", "--min-particles-per-cell", "15"]) == 2
    assert "particles per cell" in capsys.readouterr().err


def test_pure_mpc_measurement_where_the_kinetic_formula_holds():
    """λ/a = 0.5 (M = 10, Δt = 2 ps, α = 130°), where molecular chaos holds (validation: +2.5%):
    the measured D_PBC must be within the issue's 5% of the formula, plus 3 error bars."""
    import openmm_mpc
    from openmm_mpc import MBSThermostat, PeriodicBox, SlabGeometry, SRDCollision, StatePoint
    from openmm_mpc.transport.campaigns.calibration import measure_pure_mpc

    density = 10 / 0.7**3
    scene = openmm_mpc.Scene.default().replace(
        state=StatePoint(150.0, density), box=PeriodicBox(3.5, 3.5, 3.5), geometry=SlabGeometry(0.0, 0.0),
        collision=SRDCollision(0.7, 200, 130 * unit.degree, MBSThermostat(150.0)))
    measured = measure_pure_mpc(scene, collisions=500, cells_per_edge=5, max_lag_ps=40.0)
    analytic = srd_transport(0.7, 2.0, 130 * unit.degree, 10, 39.948, 150)
    assert measured.n_particles == 1250
    assert abs(measured.diffusion_periodic / analytic.diffusion - 1) < 0.05 + 3 * measured.diffusion_periodic_error / analytic.diffusion
    assert measured.diffusion_periodic_error < 0.02 * analytic.diffusion


def test_forced_amplitude_gives_back_the_decay_rate_of_the_kicked_mode():
    """The kicked mode u ← λ (u + A Δt), λ = exp(−ν k² Δt), settles at U = λ A Δt / (1 − λ); the
    estimator must return ν from it exactly (to rounding), also where ν k² Δt is not small."""
    from openmm_mpc.transport.campaigns.shear import kinematic_viscosity_from_forced_amplitude

    acceleration, interval, wave_number = 0.002, 0.3, 0.9
    for nu in (0.01, 0.13, 5.0):
        decay = np.exp(-nu * wave_number**2 * interval)
        amplitude = 0.0
        for _ in range(20000):
            amplitude = decay * (amplitude + acceleration * interval)
        estimate = kinematic_viscosity_from_forced_amplitude(amplitude, acceleration, interval, wave_number)
        assert estimate == pytest.approx(nu, rel=1e-9)
    with pytest.raises(ValueError, match="amplitude"):
        kinematic_viscosity_from_forced_amplitude(-0.01, acceleration, interval, wave_number)


def test_periodic_forcing_viscosity_where_the_formula_holds():
    """λ/a = 0.5 (M = 10, Δt = 2 ps, α = 130°): ν by periodic forcing must be within the issue's 5%
    of the formula, plus 3 error bars, with error bars below 3%. Here in a 6-cell box (k a = 1.05);
    three seeds of this run gave 1.015, 0.989 and 0.992 of the formula (errors 0.015–0.020)."""
    import openmm_mpc
    from openmm_mpc import MBSThermostat, PeriodicBox, SlabGeometry, SRDCollision, StatePoint
    from openmm_mpc.transport.campaigns.shear import measure_viscosity_periodic_forcing

    scene = openmm_mpc.Scene.default().replace(
        state=StatePoint(150.0, 10 / 0.7**3), box=PeriodicBox(4.2, 4.2, 4.2), geometry=SlabGeometry(0.0, 0.0),
        collision=SRDCollision(0.7, 200, 130 * unit.degree, MBSThermostat(150.0)))
    measured = measure_viscosity_periodic_forcing(scene, collisions=1000, cells_per_edge=6, flow_fraction=0.15)
    analytic = srd_transport(0.7, 2.0, 130 * unit.degree, 10, 39.948, 150)
    assert measured.n_particles == 2160
    nu = measured.kinematic_viscosity
    assert abs(nu.value / analytic.kinematic_viscosity - 1) < 0.05 + 3 * nu.error / analytic.kinematic_viscosity
    assert nu.error < 0.03 * analytic.kinematic_viscosity
    assert measured.shear_viscosity.value == pytest.approx(nu.value * 2160 * 39.948 / 4.2**3, rel=1e-9)


def test_cli_transport_of_the_mpc_fluid_reports_the_periodic_forcing_viscosity(tmp_path, capsys):
    """``transport --fluid mpc`` adds the periodic-forcing η of the default scene's MPC fluid, in both
    units, prints the JSON it writes, and returns 0.

    Tolerance of ν: the confirmation run of this MPC set (6,000 collisions, docs/validation.md §3d)
    measured η 2.5% below the target, where the formula is 1.4% above it: 0.96 of the formula's
    0.1323 nm²/ps. Here 300 collisions: the flow mode U cos(kz) (k = 2π/6.32 nm) has thermal
    noise √(2 k_B T/(m N)) = 0.0036 nm/ps per snapshot (N = 5074) and relaxes in 1/(ν k²) = 7.6 ps, so
    the mean over 84 ps has an error of 0.0036 √(2 · 7.6/84) = 0.0015 nm/ps, 8.5% of U ≈ 0.018 nm/ps
    (flow fraction 0.1), and ν ∝ 1/U to within AΔt/U ≈ 3%. Allowed: the 4% offset plus 3 × 8.5%."""
    import json

    from openmm_mpc.cli import main

    out = tmp_path / "transport.json"
    # An LJ result to print beside it (--beside): only the keys the summary reads.
    lj = {"fluid": "lj", "D_corrected_nm2_per_ps": 0.00557, "D_vacf_error": 0.00002, "eta_Pa_s": 1.70e-4,
          "eta_error_Pa_s": 0.05e-4, "eta_method": "green_kubo_stress", "temperature_K": 154.2}
    (tmp_path / "lj.json").write_text(json.dumps(lj))
    assert main(["transport", "--fluid", "mpc", "--frames", "60", "--frame-interval", "28", "--equilibration", "30",
                 "--forcing-collisions", "300", "--blocks", "2", "--out", str(out), "--beside",
                 str(tmp_path / "lj.json")]) == 0
    captured = capsys.readouterr()
    written = json.loads(out.read_text())
    assert json.loads(captured.out) == written
    forced = written["periodic_forcing"]
    # The measured pair: D with the Yeh–Hummer term, η by periodic forcing, and the misses of the targets.
    measured = written["measured"]
    assert measured["D_nm2_per_ps"] == written["D_corrected_nm2_per_ps"] and measured["eta_Pa_s"] == forced["eta_Pa_s"]
    assert measured["eta_vs_target"] == pytest.approx(forced["eta_Pa_s"] / 1.74e-4 - 1, rel=1e-12)
    rows = [line.split() for line in captured.err.splitlines() if line.split()[:1] in (["lj"], ["mpc"])]
    assert [row[0] for row in rows] == ["lj", "mpc"]
    assert rows[0][1:4] == ["0.005570", "±", "0.000020"] and rows[0][4] == "-0.5%" and rows[0][5] == "1.700"
    assert float(rows[1][1]) == pytest.approx(measured["D_nm2_per_ps"], abs=5e-7)
    assert forced["collisions"] == 300 and forced["n_particles"] == 5074  # 10³ cells of 0.632 nm at 20.10 nm⁻³
    assert forced["eta_Pa_s"] == pytest.approx(forced["eta_amu_per_nm_ps"] * PASCAL_SECOND_PER_MD_VISCOSITY,
                                               rel=1e-12)
    analytic = srd_transport(0.632, 0.28, 160.8 * unit.degree, 5074 / 1000, 39.948, 154)
    assert analytic.kinematic_viscosity == pytest.approx(0.1323, rel=1e-3)
    assert abs(forced["nu_nm2_per_ps"] / analytic.kinematic_viscosity - 1) < 0.04 + 3 * 0.085


def test_transport_frames_the_mpc_fluid_at_its_collision_interval(monkeypatch, capsys):
    """Without --frame-interval the MPC fluid is sampled once per collision (its velocity is constant
    in between, so the VACF's trapezoid is exact; at 20 of 28 steps the VACF's D was 11% above the
    MSD's, docs/validation.md §3d); the LJ fluid every 20 steps; an explicit value is kept."""
    from openmm_mpc import Scene
    from openmm_mpc.run import transport

    calls = []

    def fake(scene, fluid, frame_interval, **options):
        calls.append((fluid, frame_interval))
        return {"fluid": fluid, "D_corrected_nm2_per_ps": 0.0056, "D_vacf_error": 1e-5, "eta_Pa_s": 1.74e-4,
                "eta_error_Pa_s": 1e-6, "eta_method": "green_kubo_stress", "temperature_K": 154.0}

    monkeypatch.setattr(transport, "measure_transport", fake)
    scene = Scene.default()
    transport.measure_scene_transport(scene, "mpc")
    transport.measure_scene_transport(scene, "lj")
    transport.measure_scene_transport(scene, "mpc", frame_interval=7)
    assert calls == [("mpc", scene.collision.collision_interval), ("lj", 20), ("mpc", 7)]
    capsys.readouterr()
