"""SphereGeometry on the reference backend: w(r) and its cos² shell, periodic images, the scene's
checks and TOML, the collision's 1 − w(r_cm), the radial buffer force, profiles in r, a coupled run."""

import numpy as np
import pytest
from openmm import unit

from openmm_mpc import SphereGeometry, build_model
from openmm_mpc._units import kinetic_temperature
from openmm_mpc.analysis.reporters import ProfileReporter
from openmm_mpc.backends.reference.collision import assign_cells, collide, grid_shift
from openmm_mpc.backends.reference.forces import BufferForce
from openmm_mpc.physics.collision import SRDCollision
from openmm_mpc.physics.geometry import geometry_from_dict
from openmm_mpc.scene.scene import DEFAULT_BUFFER_FORCE_TABLE, Scene

from conftest import make_scene

BOX = (4.9, 4.9, 4.9)
R, SHELL = 0.7, 0.9
SPHERE = SphereGeometry(R, SHELL).placed(BOX)  # centre (2.45, 2.45, 2.45)
# A unit vector off the axes, so that every component of the minimum image matters.
U = np.array([2.0, -1.0, 2.0]) / 3.0


def points(radii, direction=U, center=SPHERE.center):
    """Points at distances ``radii`` from ``center`` along ``direction``, wrapped into the box."""
    return np.mod(np.asarray(center) + np.outer(radii, direction), BOX)


def sphere_scene(**settings):
    return make_scene(box=BOX).replace(geometry=SphereGeometry(R, SHELL), **settings)


def test_w_is_one_inside_half_at_mid_shell_zero_outside():
    # ξ = (r − R)/b: w = cos²(πξ/2) = 1/2 at ξ = 1/2, 3/4 at ξ = 1/3; the MPC side is exactly 0.
    # (The edges themselves are checked 1e-9 nm inside: a wrapped point's r carries ~1e-16 nm of rounding.)
    radii = [0.0, 0.5, R - 1e-9, R + SHELL / 2, R + SHELL / 3, R + SHELL + 1e-9, 2.0]
    w = SPHERE.switching_weight(points(radii), BOX)
    # (r − R)/b is rounded to a few ulp (r from a wrapped point: ~1e-16 nm) and |dw/dξ| ≤ π/2.
    np.testing.assert_allclose(w, [1.0, 1.0, 1.0, 0.5, 0.75, 0.0, 0.0], rtol=0, atol=1e-14)
    assert w[-1] == 0.0 and w[-2] == 0.0
    assert SPHERE.in_buffer(points(radii), BOX).tolist() == [False, False, False, True, True, False, False]


def test_w_follows_the_minimum_image_through_every_face():
    corner = SphereGeometry(R, SHELL, center=(0.1, 4.8, 0.2))  # the shell wraps through all six faces
    half = R + SHELL / 2
    for direction in np.eye(3).tolist() + (-np.eye(3)).tolist():
        at = points([half], np.array(direction), corner.center)
        assert corner.distance(at, BOX)[0] == pytest.approx(half, abs=1e-14)
        assert corner.switching_weight(at, BOX)[0] == pytest.approx(0.5, abs=1e-14)


def test_the_centre_defaults_to_the_box_middle_and_is_a_3_vector():
    assert SphereGeometry(R, SHELL).center is None and SPHERE.center == (2.45, 2.45, 2.45)
    assert SphereGeometry(R, SHELL, center=(1, 2, 3)).placed(BOX).center == (1.0, 2.0, 3.0)
    assert SphereGeometry(7 * unit.angstrom, SHELL, center=[10, 20, 30] * unit.angstrom).center == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match="^center:"):
        SphereGeometry(R, SHELL, center=(1.0, 2.0))
    with pytest.raises(ValueError, match="^atomistic_radius:"):
        SphereGeometry(-0.1, SHELL)


def test_too_large_a_sphere_is_refused_naming_the_radius():
    # R + b = 2.5 nm > 4.9/2 = 2.45 nm: a particle would see two images of the region.
    with pytest.raises(ValueError, match="^atomistic_radius: .*half the smallest box edge"):
        make_scene(box=BOX).replace(geometry=SphereGeometry(1.6, 0.9))
    make_scene(box=BOX).replace(geometry=SphereGeometry(1.55, 0.9))  # exactly half fits


def test_an_x_table_file_is_refused_with_a_sphere():
    with pytest.raises(ValueError, match="^buffer_force_table: .*radial table"):
        sphere_scene(buffer_force_table=DEFAULT_BUFFER_FORCE_TABLE)


def test_toml_round_trip(tmp_path):
    data = SPHERE.to_dict()
    assert data == {"kind": "sphere", "atomistic_radius_nm": R, "buffer_width_nm": SHELL,
                    "center_nm": [2.45, 2.45, 2.45], "switching": "cos2"}
    assert geometry_from_dict(data) == SPHERE
    scene = sphere_scene()
    path = tmp_path / "sphere.toml"
    scene.to_toml(path)
    assert Scene.from_toml(path) == scene and 'kind = "sphere"' in path.read_text()


def test_the_scene_answers_from_the_sphere():
    scene = sphere_scene()
    assert scene.has_lj and scene.has_mpc and scene.has_buffer and not scene.weights_fixed


def test_one_fluid_restrictions_of_a_sphere_scene_are_uniform():
    from openmm_mpc.transport.campaigns.measure import fluid_scene

    assert fluid_scene(sphere_scene(), "lj").fully_atomistic
    assert not fluid_scene(sphere_scene(), "mpc").has_lj


def test_collision_probability_is_one_minus_w_at_the_cells_centre_of_mass():
    """Candidate cells (>= 2 particles, P > 0) are exactly those whose centre of mass, computed here
    on the shifted grid and shifted back, has w(r_cm) < 1; collided ones are among them."""
    rng = np.random.default_rng(3)
    n = 8 * 343
    positions = rng.uniform(size=(n, 3)) * BOX
    velocities = rng.normal(size=(n, 3))
    masses = rng.uniform(30.0, 50.0, n)
    rule = SRDCollision(0.7, 1, 130 * unit.degree)
    for index in (1, 2, 3):
        _, stats = collide(positions, velocities, masses, BOX, rule, 5, index, geometry=SPHERE)
        shift = grid_shift(5, index, 0.7)
        flat, cells, shifted = assign_cells(positions, BOX, 0.7, shift)
        counts = np.bincount(flat, minlength=int(np.prod(cells)))
        mass = np.bincount(flat, masses, counts.size)
        full = counts >= 2
        r_cm = np.stack([np.bincount(flat, masses * shifted[:, k], counts.size)[full] / mass[full] - shift[k]
                         for k in range(3)], axis=1)
        w = SPHERE.switching_weight(r_cm, BOX)
        assert 0 < np.sum(w == 1.0) and 0 < np.sum((w > 0) & (w < 1))  # core, shell and MPC cells all there
        assert stats.candidate_cells == np.sum(w < 1.0)
        assert np.sum(w == 0.0) <= stats.collided_cells <= stats.candidate_cells


def radial_force_and_energy(radii, table_r, table_f, n_particles=None):
    """Forces (N×3) and energy of the reference radial BufferForce on particles at ``radii`` along U."""
    import openmm

    positions = points(radii)
    force = BufferForce(SPHERE, BOX, len(radii))
    force.set_table(table_r, table_f)
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(*(np.eye(3) * BOX))
    for _ in radii:
        system.addParticle(39.948)
    system.addForce(force.force)
    context = openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName("Reference"))
    context.setPositions(positions)
    state = context.getState(getForces=True, getEnergy=True)
    return (state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer),
            state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole), force)


def test_radial_buffer_force_is_the_table_along_r_hat_in_the_shell_only():
    table_r = np.linspace(0.0, 2.45, 8)
    table_f = np.array([9.0, -3.0, 4.0, 12.0, -6.0, 2.0, 5.0, 1.0])  # kJ/(mol nm), outward
    radii = np.array([0.3, 0.69, 0.75, 1.0, 1.15, 1.4, 1.59, 1.61, 2.2])
    forces, _, force = radial_force_and_energy(radii, table_r, table_f)
    in_shell = (radii > R) & (radii < R + SHELL)
    expected = np.where(in_shell, force.force_on(radii), 0.0)[:, None] * U
    # The expression evaluates in double precision (Reference platform): 1e-12 of the largest |F|.
    np.testing.assert_allclose(forces, expected, rtol=0, atol=1e-12 * 12.0)
    assert np.all(forces[~in_shell] == 0.0)
    np.testing.assert_allclose(force.force_on(radii), np.interp(radii, table_r, table_f), rtol=0, atol=1e-12 * 12.0)


def test_radial_buffer_energy_is_continuous_and_minus_its_derivative_is_the_force():
    table_r = np.linspace(0.0, 2.45, 8)
    table_f = np.array([9.0, -3.0, 4.0, 12.0, -6.0, 2.0, 5.0, 1.0])

    def energy(r):
        return radial_force_and_energy([r], table_r, table_f)[1]

    # U is quadratic between table nodes and F kinks only at the samples (0.35 nm apart): away from
    # them the central difference is exact but for rounding.
    dr = 1e-5
    for r in (0.8, 1.12, 1.33, 1.55):
        force = radial_force_and_energy([r], table_r, table_f)[0][0] @ U
        # energies ~10 kJ/mol carry ~1e-15 relative rounding: the difference quotient is good to ~1e-9
        assert -(energy(r + dr) - energy(r - dr)) / (2 * dr) == pytest.approx(force, abs=1e-6)
    for edge in (R, R + SHELL):  # across the shell's edges U changes by F·δ, no jump
        assert energy(edge + 1e-9) == pytest.approx(energy(edge - 1e-9), abs=1e-7)
    assert energy(0.2) == energy(0.5) and energy(1.7) == energy(2.2)  # constant outside: no force there


def test_profiles_are_in_r_in_shells_of_equal_volume():
    scene = sphere_scene(platform="Reference")
    model = build_model(scene)
    simulation = model.create_simulation()
    reporter = ProfileReporter(model, 5, n_bins=12)
    simulation.reporters.append(reporter)
    simulation.step(10)
    profiles = reporter.profiles()
    assert "r_nm" in profiles and "x_nm" not in profiles
    edges = reporter.edges
    np.testing.assert_allclose(4 / 3 * np.pi * np.diff(edges**3), reporter.bin_volume, rtol=1e-12)
    assert edges[0] == 0.0 and edges[-1] == pytest.approx(2.45, rel=1e-15)
    # Counted against the particles within L/2 of the centre (the box's corners are in no bin).
    positions = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    inside = np.sum(SPHERE.distance(positions, BOX) < 2.45)
    assert np.sum(profiles["number_density_nm3"]) * reporter.bin_volume == pytest.approx(inside, abs=2)
    # The mean w per shell falls from 1 in the core to 0 beyond the shell (bins straddle the edges).
    centers = reporter.bin_centers
    assert np.all(profiles["mean_weight"][edges[1:] < R] == 1.0)
    assert np.all(profiles["mean_weight"][edges[:-1] > R + SHELL] == 0.0)
    assert np.all(np.diff(profiles["mean_weight"][centers < R + SHELL]) <= 1e-12)


def kinetic_temperature_of(model, simulation):
    state = simulation.context.getState(getVelocities=True, getPositions=True)
    velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    return kinetic_temperature(velocities, model.masses), velocities, positions


def test_momentum_remover_stops_the_radial_buffer_force_from_making_a_flow():
    """A radial table pushes outward in the shell: its net force Σ F r̂_i does not vanish, and the
    CMMotionRemover that comes with the buffer force leaves only the last step's impulse, at most
    F · (particles in the shell) · dt, instead of letting it accumulate over the 60 steps."""
    scene = sphere_scene(platform="Reference")
    model = build_model(scene)
    assert model.momentum_remover is not None
    simulation = model.create_simulation()
    model.buffer_force.set_table([0.0, 2.45], [20.0, 20.0], simulation.context)
    simulation.step(60)
    _, velocities, positions = kinetic_temperature_of(model, simulation)
    momentum = np.linalg.norm(np.sum(model.masses[:, None] * velocities, axis=0))
    one_step = 20.0 * np.sum(SPHERE.in_buffer(positions, BOX)) * scene.run.time_step
    assert momentum <= 1.1 * one_step  # 10%: the few particles that crossed an edge in the last step


def test_the_default_shells_resolve_the_buffer_at_half_sigma():
    scene = sphere_scene()
    edges = SPHERE.profile_edges(BOX, scene.profile_bin_count)
    half_sigma = 0.5 * scene.lennard_jones.sigma
    in_buffer = edges[1:] > R
    # The count is rounded, so the widest shell beyond R is within a few per cent of σ/2.
    assert np.diff(edges)[in_buffer].max() <= 1.05 * half_sigma
    assert np.diff(edges)[in_buffer].max() >= 0.9 * half_sigma


def test_coupled_sphere_run_keeps_the_temperature():
    """300 steps (10 collisions) of the coupled sphere with no buffer force, the MBS thermostat at 150 K.
    N ≈ 2400: the kinetic temperature fluctuates by T sqrt(2/(3N)) ≈ 1.7% (2.5 K); ±5% is three of
    those standard deviations, and is what heating of the capped-core region must stay within."""
    scene = sphere_scene(platform="Reference")
    model = build_model(scene)
    simulation = model.create_simulation()
    start = np.sum(model.masses[:, None] * model.velocities.value_in_unit(unit.nanometer / unit.picosecond), axis=0)
    temperatures = []
    for _ in range(10):
        simulation.step(30)
        temperature, velocities, _ = kinetic_temperature_of(model, simulation)
        temperatures.append(temperature)
    momentum = np.sum(model.masses[:, None] * velocities, axis=0)
    # Pair forces, collisions and the CMMotionRemover conserve momentum to rounding: 1e-9 of Σ m|v|.
    scale = np.sum(model.masses * np.linalg.norm(velocities, axis=1))
    assert np.abs(momentum).max() <= 1e-9 * scale and np.abs(start).max() <= 1e-9 * scale
    assert np.all(np.abs(np.array(temperatures) / 150.0 - 1) < 0.05), temperatures


def test_a_sphere_scene_runs_through_the_workflow_with_profiles_in_r(tmp_path):
    from openmm_mpc.run.workflow import run_scene

    summary = run_scene(sphere_scene(platform="Reference", steps=60, report_interval=10), str(tmp_path))
    assert summary["profile_samples"] > 0
    assert set(summary["density_profile"]) == {"r_nm", "number_density_nm3", "error_nm3"}
    assert (tmp_path / "profiles.png").is_file()
