"""Options of the buffer-force iteration: the taper on the update's potential, the separate gain of
the long-wavelength part of the profile, and the profile's own bins."""

import numpy as np
import openmm
import pytest

from openmm_mpc import build_model
from openmm_mpc.buffer.iteration import ThermodynamicForceIteration, run_iteration
from openmm_mpc.physics.geometry import points_along_x
from conftest import make_scene

#: Bins of the prescribed profiles, nm.
BIN = 0.05


class FakeProfiles:
    """Stands in for a ProfileReporter with a prescribed density profile."""

    def __init__(self, x, density):
        self.x, self.density = x, density

    def profiles(self):
        return {"x_nm": self.x, "number_density_nm3": self.density, "number_density_error": np.zeros_like(self.x)}


def iteration_in_wide_buffer(**options):
    """A 9.8 nm box with a 1.4 nm slab and 1.4 nm buffers, its iteration (tolerance 1e-6, relaxation 0.5,
    ``options`` on top), a Reference context and the bin centres (0.05 nm)."""
    scene = make_scene(box=(9.8, 2.1, 2.1), atomistic_width=1.4, buffer_width=1.4)
    model = build_model(scene)
    iteration = ThermodynamicForceIteration(model, **{"smoothing": 0.05, "tolerance": 1e-6, "relaxation": 0.5,
                                                      **options})
    context = openmm.Context(model.system, openmm.VerletIntegrator(0.001),
                             openmm.Platform.getPlatformByName("Reference"))
    return scene, iteration, context, (np.arange(196) + 0.5) * BIN


def test_potential_taper_makes_a_well_for_a_uniform_deficit_and_keeps_the_potential_difference():
    """A density 1% low everywhere has no gradient: the force-tapered update leaves F = 0. Tapering the
    potential instead gives ΔV = −t c d (d = 0.01 n0), i.e. ΔF = c d ∂t: ±c d / edge_taper in the two
    ramps of each buffer (pointing into the buffer: a well that draws particles in), 0 where t = 1, and
    almost no net ∫ΔF dx over a buffer (the slab–MPC potential difference is kept): the central
    difference at the grid node on each edge, outside the buffer and so dropped, carries at most
    ΔV(h)/2 = ramp h / 2 of it (h the grid spacing). Checked 0.02 nm clear of the ramps' kinks, where
    the grid's central difference is exact for a linear t (rtol 1e-9)."""
    scene, force_mode, context, x = iteration_in_wide_buffer()
    n0 = scene.state.number_density
    deficit = 0.01 * n0
    force_mode.update(FakeProfiles(x, np.full(x.size, n0 - deficit)), context)
    assert np.all(force_mode.force == 0.0)
    taper = 0.2
    _, potential_mode, context, _ = iteration_in_wide_buffer(taper="potential", edge_taper=taper)
    potential_mode.update(FakeProfiles(x, np.full(x.size, n0 - deficit)), context)
    grid, force = potential_mode.grid, potential_mode.force
    depth = np.abs(grid - scene.geometry.center) - 0.7  # from the slab's edge into the buffer, nm
    ramp = potential_mode.prefactor * deficit / taper
    inner_ramp = (depth > 0.02) & (depth < taper - 0.02)
    outer_ramp = (depth > 1.4 - taper + 0.02) & (depth < 1.4 - 0.02)
    outward = np.sign(grid - scene.geometry.center)
    np.testing.assert_allclose(force[inner_ramp], ramp * outward[inner_ramp], rtol=1e-9)
    np.testing.assert_allclose(force[outer_ramp], -ramp * outward[outer_ramp], rtol=1e-9)
    assert np.all(np.abs(force[(depth > taper + 0.02) & (depth < 1.4 - taper - 0.02)]) < 1e-9 * ramp)
    left = grid < scene.geometry.center
    spacing = grid[1] - grid[0]
    assert abs(force[left].sum() * spacing) <= ramp * spacing  # two edges, ramp h / 2 each
    assert abs(force[left].sum() * spacing) < 0.05 * ramp * taper  # against the well's depth


def test_potential_taper_needs_a_ramp():
    scene = make_scene(box=(9.8, 2.1, 2.1), atomistic_width=1.4, buffer_width=1.4)
    model = build_model(scene)
    with pytest.raises(ValueError, match="edge_taper"):
        ThermodynamicForceIteration(model, taper="potential", edge_taper=0.0)
    with pytest.raises(ValueError, match="taper"):
        ThermodynamicForceIteration(model, taper="density")
    with pytest.raises(ValueError, match="long_wavelength_compressibility"):
        ThermodynamicForceIteration(model, long_wavelength_compressibility=-1.0)


@pytest.mark.parametrize("option, value", [("relaxation", 0.0), ("smoothing", 0.0), ("tolerance", -0.1),
                                           ("edge_taper", -0.1), ("compressibility", -1.0), ("taper", "density"),
                                           ("long_wavelength", 0.0)])
def test_equilibrate_refuses_an_option_with_the_iterations_own_message(option, value):
    """One rule, one place: ``openmm-mpc equilibrate`` checks before it builds anything, with the very
    check (and message) the iteration applies."""
    from openmm_mpc.run.equilibrate import check_equilibrate_options

    model = build_model(make_scene(box=(9.8, 2.1, 2.1), atomistic_width=1.4, buffer_width=1.4))
    options = {"tolerance": 0.02, "relaxation": 0.5, "smoothing": 0.2, "edge_taper": 0.2, "compressibility": None,
               "taper": "force", "long_wavelength": 0.3, option: value}
    with pytest.raises(ValueError) as from_iteration:
        ThermodynamicForceIteration(model, **options)
    with pytest.raises(ValueError) as from_equilibrate:
        check_equilibrate_options(1, 0, 100, **options)
    assert str(from_equilibrate.value) == str(from_iteration.value)
    assert str(from_iteration.value).startswith(f"{option}: must be")


def test_long_wavelength_gain_acts_on_a_ramp_and_not_on_a_ripple_of_period_sigma():
    """κ_L = κ/3 makes the long-wavelength gain c_L = 3 c. A density ramp (slope ±2 nm⁻⁴ between 1 and
    3 nm from the centre) is long-wavelength: inside the buffer, 0.5 nm clear of the ramp's kinks (more
    than the 4 × 0.1 nm reach of the long smoothing), the increment is 3 times that with one gain
    (rtol 1e-9). A ripple of period σ = 0.34 nm is not: after the 0.1 nm smoothing its long part is
    exp(−(2π 0.1/0.34)²/2) = 0.18 of it and with the default 0.3 nm below 1e-6, so the increment with
    κ_L differs from that without by less than 2 × 1e-3 of its largest value (the truncated
    Gaussian's leakage, exp(−8) ≈ 3e-4, times c_L/c − 1 = 2)."""
    scene, single, context, x = iteration_in_wide_buffer(edge_taper=0.1)
    kappa = single.compressibility
    _, split, split_context, _ = iteration_in_wide_buffer(edge_taper=0.1, long_wavelength=0.1,
                                                          long_wavelength_compressibility=kappa / 3)
    assert split.long_wavelength_prefactor == pytest.approx(3 * split.prefactor, rel=1e-12)
    n0, distance = scene.state.number_density, np.abs(x - scene.geometry.center)
    ramp = n0 + 2.0 * np.clip(3.0 - distance, 0.0, 2.0)
    single.update(FakeProfiles(x, ramp), context)
    split.update(FakeProfiles(x, ramp), split_context)
    grid_distance = np.abs(single.grid - scene.geometry.center)
    clear = (grid_distance > 1.5) & (grid_distance < 1.95)
    assert np.all(single.force[clear] != 0.0)
    np.testing.assert_allclose(split.force[clear], 3 * single.force[clear], rtol=1e-9)

    ripple = n0 * (1 + 0.02 * np.cos(2 * np.pi * distance / 0.34))
    _, single, context, _ = iteration_in_wide_buffer(edge_taper=0.1)
    _, split, split_context, _ = iteration_in_wide_buffer(edge_taper=0.1, long_wavelength_compressibility=kappa / 3)
    single.update(FakeProfiles(x, ripple), context)
    split.update(FakeProfiles(x, ripple), split_context)
    scale = np.abs(single.force).max()
    assert scale > 0
    assert np.abs(split.force - single.force).max() < 2e-3 * scale


def test_run_iteration_profiles_in_the_bins_it_is_given():
    """``bin_width`` = 0.0875 nm in the 4.9 nm box: round(4.9 / 0.0875) = 56 bins, not the scene's
    round(4.9 / 0.17) = 29 (σ/2); the iteration's profile and its recorded centres have that many."""
    scene = make_scene()
    model = build_model(scene)
    simulation = model.create_simulation()
    iteration = run_iteration(model, simulation, iterations=1, equilibration_steps=0, sampling_steps=40,
                              sample_interval=20, bin_width=0.0875, tolerance=1e-6)
    result = iteration.history[0]
    assert scene.profile_bin_count == 29
    assert result.density.size == 56 and result.bin_centers.size == 56
    np.testing.assert_allclose(np.diff(result.bin_centers), 4.9 / 56, rtol=1e-12)
    assert np.all(np.isin(np.flatnonzero(iteration.force), np.flatnonzero(
        scene.geometry.in_buffer(points_along_x(iteration.grid), scene.box.lengths))))


def test_atomistic_density_correction_raises_the_region_by_c_times_its_excess():
    """A density 3% high everywhere: the potential-tapered update alone keeps the potential
    difference across each buffer (its ∫ΔF dx is almost 0, first test). The atomistic region's
    correction adds ΔV_A w(x), ΔV_A = c × 0.03 n0, i.e. ΔF = −ΔV_A ∂w: with the cos² shape
    w = cos²(π d / 2W) (d the depth into the buffer, W = 1.4 nm) that is
    ΔV_A (π / 2W) sin(π d / W) pointing out of the slab, whose central difference on the grid (h =
    0.01 nm) is exact to (π h / W)² / 6 ≈ 1e-4 of its peak inside the buffer (atol 1e-3 of the peak);
    on the node at each edge, where w' = 0 but the difference straddles the kink of w (1 on one side,
    1 − (π h / 2W)² on the other), it is π h / 4W ≈ 0.006 of the peak (bound: twice that); ∫ΔF dx over a buffer
    is ΔV_A: the slab is raised by c times its excess against the MPC fluid (rtol 1e-3: the
    trapezoid sum of a sine whose ends vanish). With the gain of the long wavelength set, that gain
    is the one used (κ_L = κ/3: three times the correction)."""
    scene, plain, context, x = iteration_in_wide_buffer(taper="potential", edge_taper=0.2)
    n0 = scene.state.number_density
    excess = np.full(x.size, 1.03 * n0)
    plain.update(FakeProfiles(x, excess), context)
    _, corrected, context, _ = iteration_in_wide_buffer(taper="potential", edge_taper=0.2,
                                                        atomistic_density_correction=True)
    corrected.update(FakeProfiles(x, excess), context)
    grid, width = corrected.grid, 1.4
    level = corrected.prefactor * 0.03 * n0
    depth = np.abs(grid - scene.geometry.center) - 0.7
    spacing = grid[1] - grid[0]
    edge = (np.abs(depth) < spacing / 2) | (np.abs(depth - width) < spacing / 2)
    inside = (depth > 0) & (depth < width) & ~edge
    outward = np.sign(grid - scene.geometry.center)
    expected = np.where(inside, level * np.pi / (2 * width) * np.sin(np.pi * depth / width) * outward, 0.0)
    added = corrected.force - plain.force
    peak = level * np.pi / (2 * width)
    assert np.count_nonzero(edge) == 4
    np.testing.assert_allclose(added[~edge], expected[~edge], rtol=0, atol=1e-3 * peak)
    assert np.all(np.abs(added[edge]) <= 2 * np.pi * spacing / (4 * width) * peak)
    right = grid > scene.geometry.center
    assert added[right].sum() * spacing == pytest.approx(level, rel=1e-3)

    kappa = corrected.compressibility
    _, split, context, _ = iteration_in_wide_buffer(taper="potential", edge_taper=0.2, long_wavelength=0.1,
                                                    long_wavelength_compressibility=kappa / 3,
                                                    atomistic_density_correction=True)
    split.update(FakeProfiles(x, excess), context)
    _, split_plain, context, _ = iteration_in_wide_buffer(taper="potential", edge_taper=0.2, long_wavelength=0.1,
                                                          long_wavelength_compressibility=kappa / 3)
    split_plain.update(FakeProfiles(x, excess), context)
    assert (split.force - split_plain.force)[right].sum() * spacing == pytest.approx(3 * level, rel=1e-3)


def test_atomistic_density_correction_must_be_a_bool():
    model = build_model(make_scene(box=(9.8, 2.1, 2.1), atomistic_width=1.4, buffer_width=1.4))
    with pytest.raises(TypeError, match="atomistic_density_correction"):
        ThermodynamicForceIteration(model, atomistic_density_correction="yes")
