"""The thermodynamic force: table files, the update rule, mirror symmetry, scenes that name a table."""

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc.physics.geometry import points_along_x
from openmm_mpc import Scene, build_model
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.buffer.iteration import ThermodynamicForceIteration, mirror_symmetric, read_table, write_table
from conftest import make_scene


def reference_context(model):
    return openmm.Context(model.system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))


class FakeProfiles:
    """Stands in for a ProfileReporter with a prescribed density profile."""

    def __init__(self, x, density):
        self.x, self.density = x, density

    def profiles(self):
        return {"x_nm": self.x, "number_density_nm3": self.density, "number_density_error": np.zeros_like(self.x)}


def test_table_round_trip_with_units(tmp_path):
    path = tmp_path / "force.csv"
    x = np.linspace(0, 4.9, 50)
    write_table(path, x * unit.nanometer, np.sin(x) * unit.kilocalorie_per_mole / unit.angstrom)
    read_x, read_force = read_table(path)
    assert np.allclose(read_x.value_in_unit(unit.nanometer), x, rtol=1e-9)
    assert np.allclose(read_force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer), 41.84 * np.sin(x), rtol=1e-9)
    (tmp_path / "bad.csv").write_text("x,F\n0,1\n")
    with pytest.raises(ValueError, match="header"):
        read_table(tmp_path / "bad.csv")


def test_mirror_symmetry_about_the_slab_centre():
    x = (np.arange(40) + 0.5) * 0.1
    profile = 1.0 + 0.3 * x
    symmetric = mirror_symmetric(profile, x, 2.0, 4.0)
    assert np.allclose(symmetric, symmetric[::-1], rtol=0, atol=1e-12)  # centre 2.0 is the box middle
    assert np.allclose(mirror_symmetric(symmetric, x, 2.0, 4.0), symmetric, rtol=0, atol=1e-12)


def bump_iteration(**options):
    """A 9.8 nm box with 1.4 nm slab and buffers, its iteration (smoothing 0.05 nm, tolerance 1e-6,
    ``options`` on top), a Reference context, the bin centres x (0.05 nm) and a symmetric triangular
    bump about the centre: slope ±1 nm⁻¹ between 1 and 3 nm from it, height 2 (flat on top)."""
    scene = make_scene(box=(9.8, 2.1, 2.1), atomistic_width=1.4, buffer_width=1.4)
    model = build_model(scene)
    iteration = ThermodynamicForceIteration(model, **{"smoothing": 0.05, "tolerance": 1e-6, **options})
    x = (np.arange(196) + 0.5) * 0.05
    bump = np.clip(3.0 - np.abs(x - scene.geometry.center), 0.0, 2.0)
    return scene, reference_context(model), iteration, x, bump


def test_update_is_minus_c_grad_rho_inside_the_buffer_only():
    scene, context, iteration, x, bump = bump_iteration(relaxation=0.5)
    n0 = scene.state.number_density
    assert iteration.prefactor == pytest.approx(0.5 * BOLTZMANN * scene.state.temperature / n0)
    # Symmetric triangular bump about the centre: gradient ±g on either side, flat at the top.
    g = 2.0
    density = n0 + g * bump
    result = iteration.update(FakeProfiles(x, density), context)
    assert result.max_density_deviation == pytest.approx(4.0 / n0, rel=0.02)
    grid = iteration.grid
    grid_distance = np.abs(grid - scene.geometry.center)
    inside = scene.geometry.in_buffer(points_along_x(grid), scene.box.lengths)
    assert np.all(iteration.force[~inside] == 0.0)
    # Away from the kinks at distance 1 and 3 by the smoothing kernel (truncated at 4σ = 0.2 nm),
    # the central-difference stencil (0.05 nm) and the bin-to-grid interpolation (0.05 nm): ∇ρ = ∓g.
    interior = inside & (grid_distance > 1.35) & (grid_distance < 1.9)
    expected = -iteration.prefactor * np.where(grid > scene.geometry.center, -g, g)
    assert np.allclose(iteration.force[interior], expected[interior], rtol=1e-6)
    # The force pushes particles away from the density excess, outwards on both sides.
    assert np.all(np.sign(iteration.force[interior]) == np.sign(grid[interior] - scene.geometry.center))


def test_taper_scales_each_update_so_repeated_updates_add_up():
    """The same profile twice gives twice the first force everywhere in the buffer, taper zones
    included (the fixed point of the update is a flat density wherever the taper is > 0)."""
    scene, context, iteration, x, bump = bump_iteration(relaxation=0.5, backtrack_factor=10)
    density = scene.state.number_density + 2.0 * bump
    iteration.update(FakeProfiles(x, density), context)
    first = iteration.force.copy()
    iteration.update(FakeProfiles(x, density), context)
    tapered = (iteration.taper > 0) & (iteration.taper < 1) & (first != 0)
    assert tapered.any()
    np.testing.assert_allclose(iteration.force, 2 * first, rtol=1e-12, atol=0)


def test_converged_profile_leaves_the_force_unchanged():
    scene = make_scene()
    model = build_model(scene)
    context = reference_context(model)
    iteration = ThermodynamicForceIteration(model, tolerance=0.02)
    x = (np.arange(28) + 0.5) * 0.175
    iteration.update(FakeProfiles(x, np.full(28, scene.state.number_density * 1.01)), context)
    assert iteration.converged and np.all(iteration.force == 0.0)


def test_scene_naming_a_table_applies_it(tmp_path):
    scene = make_scene()
    path = tmp_path / "force.csv"
    x = np.linspace(0, scene.box.lengths[0], 30)
    geometry = scene.geometry.placed(scene.box.lengths)
    force = np.where(geometry.in_buffer(geometry.points_at(x), scene.box.lengths), 3.0, 0.0)  # where it acts
    assert np.count_nonzero(force) >= 8
    write_table(path, x, force)
    named = scene.replace(buffer_force_table=str(path))
    toml = tmp_path / "scene.toml"
    named.to_toml(toml)
    loaded = Scene.from_toml(toml)
    assert loaded.buffer_force_table == str(path)
    model = build_model(loaded)
    expected = np.interp(model.buffer_force.grid, x, force)
    # the file keeps 10 digits of x too (5e-10 nm at 4.9 nm): where F steps from 0 to 3 over one node spacing
    # (0.17 nm) that moves F by its slope (18 kJ/mol/nm2) times that, 9e-9
    assert np.allclose(model.buffer_force.table, expected, rtol=1e-9, atol=1e-8)
    with pytest.raises(ValueError, match="buffer_force_table"):
        scene.replace(buffer_force_table=str(tmp_path / "missing.csv"))
    with pytest.raises(ValueError, match="buffer_force_table"):
        make_scene(buffer_width=0.0).replace(buffer_force_table=str(path))


def test_equilibrate_cli_writes_a_reusable_table_only_when_converged(tmp_path, capsys):
    """Two iterations at the default tolerance do not converge: exit 4, one line saying so, the record and
    figure but no scene.toml or thermodynamic_force.csv (before: exit 0 and iteration 0's all-zero table
    named by scene.toml). A tolerance the start meets converges: exit 0 and a scene.toml that reuses it."""
    import json
    from openmm_mpc.cli import main
    scene = make_scene()
    scene.to_toml(tmp_path / "scene.toml")
    out = tmp_path / "eq"
    options = ["--config", str(tmp_path / "scene.toml"), "--out", str(out), "--iterations", "2",
               "--equilibration-steps", "30", "--sampling-steps", "200", "--backend", "reference"]
    assert main(["equilibrate", *options]) == 4
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("openmm-mpc: error: equilibrate: did not converge after 2")
    record = json.loads((out / "iterations.json").read_text())
    assert len(record["iterations"]) == 2 and record["converged"] is False
    assert (out / "thermodynamic_force.png").stat().st_size > 0
    assert not (out / "scene.toml").exists() and not (out / "thermodynamic_force.csv").exists()
    best = record["iterations"][record["table_from_iteration"]]
    assert best["max_density_deviation"] == min(item["max_density_deviation"] for item in record["iterations"])
    assert np.any(np.array(record["iterations"][1]["force_kJ_per_mol_nm"]) != 0.0)  # the first update acted
    kept = out / "thermodynamic_force_unconverged.csv"
    assert kept.exists() == bool(np.any(np.array(best["force_kJ_per_mol_nm"]) != 0.0))
    if kept.exists():
        x, force = read_table(kept)
        assert np.allclose(force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer),
                           best["force_kJ_per_mol_nm"], rtol=1e-9, atol=1e-12)

    converged = tmp_path / "converged"
    options[options.index(str(out))] = str(converged)
    assert main(["equilibrate", *options, "--tolerance", "10"]) == 0
    record = json.loads((converged / "iterations.json").read_text())
    assert record["converged"] is True and len(record["iterations"]) == 1
    x, force = read_table(converged / "thermodynamic_force.csv")
    x = x.value_in_unit(unit.nanometer)
    force = force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    outside = ~scene.geometry.in_buffer(points_along_x(x), scene.box.lengths)
    assert np.all(force[outside] == 0.0)
    reused = build_model(Scene.from_toml(converged / "scene.toml")).buffer_force
    assert np.allclose(reused.table, np.interp(reused.grid, x, force), rtol=0, atol=1e-9)


def test_an_overshooting_step_is_taken_back_with_half_the_relaxation():
    scene, context, iteration, x, bump = bump_iteration(relaxation=1.0)
    n0 = scene.state.number_density
    iteration.update(FakeProfiles(x, n0 + 1.0 * bump), context)  # deviation 2/n0
    first_force = iteration.force.copy()
    assert np.any(first_force != 0.0)
    iteration.update(FakeProfiles(x, n0 + 0.8 * bump), context)  # better: a normal step
    second_force = iteration.force.copy()
    iteration.update(FakeProfiles(x, n0 + 3.0 * bump), context)  # > 1.5 × the best: overshoot
    assert iteration.relaxation == 0.5
    assert np.array_equal(iteration.force, first_force)  # back to the force measured best (iteration 1)
    assert iteration.best.iteration == 1 and np.array_equal(iteration.best.force, first_force)
    assert not np.array_equal(second_force, first_force)


def test_shipped_example_table_loads_and_acts_only_in_the_buffers():
    import os

    path = os.path.join(os.path.dirname(__file__), "..", "examples", "default_with_buffer_force.toml")
    scene = Scene.from_toml(path)
    x, force = read_table(scene.buffer_force_table)
    x, force = x.value_in_unit(unit.nanometer), force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    inside = scene.geometry.in_buffer(points_along_x(x), scene.box.lengths)
    assert np.all(force[~inside] == 0.0) and np.abs(force[inside]).max() > 1.0
    # Mirror symmetry about the slab centre: F(x_c + s) = −F(x_c − s) (to the 1e-10 of the CSV digits).
    mirrored = np.interp(np.mod(2 * scene.geometry.center - x, scene.box.lengths[0]), x, force)
    assert np.max(np.abs(force + mirrored)) < 1e-6 * np.abs(force).max() + 1e-9
