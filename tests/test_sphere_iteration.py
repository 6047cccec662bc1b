"""The buffer-force iteration in a sphere's r: the update, r tables on disk, a short real iteration."""

import json

import numpy as np
import openmm
import pytest
from openmm import unit

from openmm_mpc import Scene, SphereGeometry, build_model
from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.buffer.iteration import (TABLE_HEADERS, ThermodynamicForceIteration, read_table, run_iteration,
                                         smooth_nonuniform, write_table)
from conftest import make_scene

BOX = (4.9, 4.9, 4.9)
R, SHELL = 0.7, 0.9
FORCE = unit.kilojoule_per_mole / unit.nanometer


def sphere_scene(**settings):
    return make_scene(box=BOX).replace(geometry=SphereGeometry(R, SHELL), **settings)


class FakeProfiles:
    """Stands in for a ProfileReporter of a sphere with a prescribed density profile n(r)."""

    def __init__(self, r, density):
        self.r, self.density = r, density

    def profiles(self):
        return {"r_nm": self.r, "number_density_nm3": self.density, "number_density_error": np.zeros_like(self.r)}


def reference_context(model):
    return openmm.Context(model.system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))


def test_smoothing_keeps_a_line_on_the_non_uniform_shell_centres():
    # The equal-volume shell centres: spacing from ~0.4 nm in the core to ~0.014 nm at L/2. A local
    # linear fit reproduces a line exactly whatever the spacing and at both ends; what is left is
    # rounding of sums of ~60 terms of size ~1 (1e-12 is 10⁴ ulp).
    r = ProfileReporter(build_model(sphere_scene()), 1).bin_centers
    line = 3.0 - 0.5 * r
    for sigma in (0.05, 0.2, 1.0):
        np.testing.assert_allclose(smooth_nonuniform(line, r, sigma), line, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.gradient(smooth_nonuniform(line, r, 0.2), r), -0.5, rtol=0, atol=1e-11)


def test_radial_update_is_minus_c_dn_dr_tapered_in_the_shell_and_zero_outside():
    scene = sphere_scene()
    model = build_model(scene)
    iteration = ThermodynamicForceIteration(model, relaxation=0.5, tolerance=1e-6)
    assert iteration.coordinate == "r"
    n0 = scene.state.number_density
    r = ProfileReporter(model, 1).bin_centers
    # An excess that falls linearly outward, g nm⁻⁴, over the whole range: ∂_r n = −g everywhere.
    g = 1.5
    density = n0 + g * (r[-1] - r)
    result = iteration.update(FakeProfiles(r, density), reference_context(model))
    # The line survives the smoothing (previous test), so the deviation is the largest excess, at the
    # first shell centre, to rounding.
    assert result.max_density_deviation == pytest.approx(g * (r[-1] - r[0]) / n0, rel=1e-12)
    grid = iteration.grid
    inside = scene.geometry.in_buffer(scene.geometry.points_at(grid), scene.box.lengths)
    assert inside.any() and np.all(iteration.force[~inside] == 0.0)
    # F = −c t ∂_r n = +c t g: outward, away from the excess, with the taper t ramping over 0.2 nm from
    # both edges of the shell. The slope is exact on the shell centres (np.gradient is exact for a
    # line) and so is its interpolation onto the table grid; 1e-9 covers the rounding.
    depth = grid - R
    taper = np.clip(np.minimum(depth, SHELL - depth) / 0.2, 0.0, 1.0)
    expected = iteration.prefactor * g * taper
    np.testing.assert_allclose(iteration.force[inside], expected[inside], rtol=1e-9, atol=0)
    assert np.all(iteration.force[inside & (taper > 0)] > 0.0)
    np.testing.assert_array_equal(model.buffer_force.table, iteration.force)  # pushed into the force


def test_with_a_core_reach_the_update_keeps_the_reachs_values_and_clears_only_beyond_it():
    # A table non-zero everywhere, a reach of 0.3 nm: the update is tapered to 0 at R, so over
    # R - 0.3 < r <= R the table keeps its values exactly; outside R - 0.3 ... R + b it is cleared.
    scene = sphere_scene(buffer_core_reach=0.3)
    model = build_model(scene)
    grid = model.buffer_force.grid
    model.buffer_force.set_table(grid, np.full(grid.size, 4.0))
    iteration = ThermodynamicForceIteration(model, relaxation=0.5, tolerance=1e-6)
    r = ProfileReporter(model, 1).bin_centers
    iteration.update(FakeProfiles(r, scene.state.number_density + 1.5 * (r[-1] - r)), reference_context(model))
    reach = (grid > R - 0.3 + 1e-9) & (grid <= R)  # the node at R - 0.3 itself is on the edge: left out
    acting = scene.geometry.in_buffer(scene.geometry.points_at(grid), scene.box.lengths, 0.3)
    assert reach.sum() == 29 and np.all(acting[reach])
    np.testing.assert_array_equal(iteration.force[reach], 4.0)
    assert np.all(iteration.force[~acting] == 0.0)


def test_r_table_round_trip_and_the_header_names_the_coordinate(tmp_path):
    path = tmp_path / "radial.csv"
    r = np.linspace(0.0, 2.45, 30)
    shape = np.where((r >= R) & (r <= R + SHELL), np.sin(r), 0.0)  # F only where the force acts (R = 0.7, 1.6 nm)
    write_table(path, r * unit.nanometer, shape * unit.kilocalorie_per_mole / unit.angstrom, "r")
    assert path.read_text().splitlines()[0] == TABLE_HEADERS["r"] == "r_nm,force_kJ_per_mol_nm"
    read_r, read_force = read_table(path, "r")
    # 10 significant digits in the file: 1e-9 relative.
    np.testing.assert_allclose(read_r.value_in_unit(unit.nanometer), r, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(read_force.value_in_unit(FORCE), 41.84 * shape, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="header 'x_nm"):
        read_table(path, "x")
    with pytest.raises(ValueError, match="coordinate"):
        write_table(tmp_path / "bad.csv", r, r, "z")

    # A sphere's scene takes the r table and its model holds it; a slab's refuses it, naming the header.
    scene = sphere_scene(buffer_force_table=str(path))
    table = build_model(scene).buffer_force
    # The file's 10 digits, interpolated linearly (a convex combination keeps the 1e-9 relative), except
    # where F steps from 0 at the layer's edges: there the nodes' r, good to 2.5e-10 nm, move F by its slope
    # (about 400 kJ/mol/nm2) times that, 1e-7.
    np.testing.assert_allclose(table.table, np.interp(table.grid, r, 41.84 * shape), rtol=1e-9, atol=2e-7)
    with pytest.raises(ValueError, match="^buffer_force_table: .*holds F\\(r\\).*table F\\(x\\)"):
        make_scene().replace(buffer_force_table=str(path))
    x_path = tmp_path / "slab.csv"
    write_table(x_path, r, r)
    with pytest.raises(ValueError, match="^buffer_force_table: .*holds F\\(x\\).*radial table F\\(r\\)"):
        sphere_scene(buffer_force_table=str(x_path))


def test_equilibrate_cli_with_a_sphere_writes_an_r_table_that_its_scene_reuses(tmp_path):
    """``openmm-mpc equilibrate --config sphere.toml``: a tolerance the start meets converges at
    iteration 0 and writes an r table (all zero, the start), a record keyed by r and a scene.toml
    that loads it back into a sphere's model."""
    from openmm_mpc.cli import main

    sphere_scene().to_toml(tmp_path / "sphere.toml")
    out = tmp_path / "eq"
    assert main(["equilibrate", "--config", str(tmp_path / "sphere.toml"), "--out", str(out), "--iterations", "2",
                 "--equilibration-steps", "20", "--sampling-steps", "100", "--backend", "reference",
                 "--tolerance", "10"]) == 0
    record = json.loads((out / "iterations.json").read_text())
    assert record["converged"] is True and len(record["iterations"]) == 1
    assert "profile_r_nm" in record and "force_r_nm" in record and "profile_x_nm" not in record
    assert (out / "thermodynamic_force.csv").read_text().splitlines()[0] == TABLE_HEADERS["r"]
    assert (out / "thermodynamic_force.png").stat().st_size > 0
    reused = Scene.from_toml(out / "scene.toml")
    assert isinstance(reused.geometry, SphereGeometry) and reused.buffer_force_table == str(out / "thermodynamic_force.csv")
    assert np.all(build_model(reused).buffer_force.table == 0.0)


def test_a_short_real_iteration_does_not_let_the_shell_deviation_grow():
    """Four iterations of 100 + 400 steps on a 4.9 nm cube with R = 0.7 nm and a 0.9 nm shell
    (reference backend), after 600 steps without a buffer force.

    Physics: the LJ liquid at ρ* = 0.8, T* = 1.25 has a higher pressure than the ideal MPC gas at
    the same n, so without a force the LJ side empties: n(r) has a deficit, deepest in the inner
    part of the shell, and rises through its outer part to the MPC bulk. The update F −= c ∂_r n
    must then build an inward force (F_r < 0) across that rise, and the shell's largest
    deviation must not grow beyond its start by more than sampling noise: the smoothed profile at
    any r is a weighted mean of nearby bins (local-linear weights, positive but for a small
    negative tail where the kernel is one-sided), so its standard error is about at most the largest
    per-bin error e of the shell bins (the reporter's, over samples taken as independent); the
    difference of two such maxima has at most √2 e, and we allow 3 of those (3√2 e ≈ 4 e).
    """
    scene = sphere_scene()
    model = build_model(scene)
    simulation = model.create_simulation()
    simulation.step(600)
    iteration = run_iteration(model, simulation, iterations=4, equilibration_steps=100, sampling_steps=400,
                              sample_interval=20, tolerance=1e-6, relaxation=1.0)
    n0 = scene.state.number_density
    r = ProfileReporter(model, 1).bin_centers
    shell_bins = scene.geometry.in_buffer(scene.geometry.points_at(r), scene.box.lengths)
    first, last = iteration.history[0], iteration.history[-1]
    noise = max(np.nanmax(item.density_error[shell_bins]) for item in (first, last)) / n0
    assert 0.0 < noise < 0.2  # the errors exist and are small against the deviations compared
    assert last.max_density_deviation_in_buffer <= first.max_density_deviation_in_buffer + 3 * np.sqrt(2) * noise
    # Inward across the rise to the bulk, 1.2 to 1.5 nm (past the taper of the inner edge, short of the
    # outer one), where the deficit closes within a few tenths of a nm: a slope far above its noise after
    # a 0.2 nm smoothing, in every profile; zero outside the shell.
    grid = iteration.grid
    steep = (grid > R + 0.5) & (grid < R + 0.8)
    assert np.all(last.force[steep] < 0.0)
    inside = scene.geometry.in_buffer(scene.geometry.points_at(grid), scene.box.lengths)
    assert np.all(last.force[~inside] == 0.0)


def test_a_table_with_force_where_none_acts_is_refused_by_name_and_taken_once_the_reach_covers_it(tmp_path):
    # R = 0.7 nm: with no reach the force acts on 0.7-1.6 nm, so a value at 0.5 nm would never be felt
    r = np.round(np.arange(0.0, 2.46, 0.01), 2)
    force = np.where((r >= 0.5) & (r <= 1.6), 1.0, 0.0)
    write_table(tmp_path / "t.csv", r * unit.nanometer, force * FORCE, "r")
    with pytest.raises(ValueError, match=r"buffer_force_table: .* nonzero at r = 0\.5 nm, where the force never acts "
                                         r"\(only 0\.7-1\.6 nm"):
        sphere_scene(buffer_force_table=str(tmp_path / "t.csv"))
    with pytest.raises(ValueError, match=r"nonzero at r = 0\.5 nm.*only 0\.6-1\.6 nm"):
        sphere_scene(buffer_force_table=str(tmp_path / "t.csv"), buffer_core_reach=0.1)
    # a node on the layer's edge shapes the force just inside it, so it counts as used
    assert sphere_scene(buffer_force_table=str(tmp_path / "t.csv"), buffer_core_reach=0.2).buffer_core_reach == 0.2
    beyond = np.where(r > 2.0, 1.0, 0.0)  # past the shell's outer edge (1.6 nm): the MPC side
    write_table(tmp_path / "out.csv", r * unit.nanometer, beyond * FORCE, "r")
    with pytest.raises(ValueError, match=r"nonzero at r = 2\.01 nm"):
        sphere_scene(buffer_force_table=str(tmp_path / "out.csv"))
