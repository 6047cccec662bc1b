"""A buffer force that reaches into the core (``Scene(buffer_core_reach)``, ``BufferForce.setCoreReach``).

With a reach d the table acts on R − d < r < R + b (a slab: each layer widened towards the mid-plane),
the same interpolant as in the shell, and nowhere else; d = 0 is the shell alone. The plugin's own
tests check the host code against hand-computed forces and the device against the host
(plugin/tests/TestSphereGeometry.cpp, TestBufferForce.cpp, opencl/TestOpenCLBufferForce.cpp). Here:
the scene option (TOML, units, refusals), both backends giving the same forces, the Python mask the
iteration updates the table on matching where the plugin acts, and the switching-shaped motion
correction keeping the whole step of a force that reaches in.
"""

import numpy as np
import openmm
import pytest
from openmm import unit

import openmm_mpc
from openmm_mpc import SlabGeometry, SphereGeometry
from openmm_mpc.backends.reference.forces import BufferForce as ReferenceBufferForce
from openmm_mpc.buffer.motion_correction import switching_shaped_field

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from openmm_mpc.backends.native.backend import NativeBufferForce  # noqa: E402
from native_helpers import make_context, make_system  # noqa: E402

BOX = (4.9, 4.9, 4.9)
REACH = 0.3
FORCE_UNIT = unit.kilojoule_per_mole / unit.nanometer


def sphere_scene(**changes):
    changes = {"box": openmm_mpc.PeriodicBox(*BOX), "geometry": SphereGeometry(1.0, 0.7), **changes}
    return openmm_mpc.Scene.formula_matched().replace(**changes)


def forces_of(buffer, positions):
    context, _ = make_context(make_system(np.full(len(positions), 39.948), BOX, [buffer.force]), positions)
    state = context.getState(getForces=True, getEnergy=True)
    return state.getForces(asNumpy=True).value_in_unit(FORCE_UNIT), state.getPotentialEnergy().value_in_unit(
        unit.kilojoule_per_mole)


@pytest.mark.parametrize("geometry", [SphereGeometry(1.0, 0.7).placed(BOX), SlabGeometry(2.0, 0.7).placed(BOX)],
                         ids=["sphere", "slab"])
def test_the_force_acts_from_the_reach_to_the_outer_edge_alike_on_both_backends(geometry):
    rng = np.random.default_rng(3)
    positions = rng.uniform(0.0, 1.0, (2000, 3)) * BOX
    results = []
    for make in (lambda: NativeBufferForce(geometry, BOX, core_reach=REACH),
                 lambda: ReferenceBufferForce(geometry, BOX, len(positions), core_reach=REACH)):
        buffer = make()
        buffer.set_table([0.0, buffer.extent], [7.0, -5.0])  # non-zero everywhere: where it acts is the mask
        results.append((forces_of(buffer, positions), buffer))
    ((forces, energy), buffer), ((reference_forces, reference_energy), _) = results
    acting = geometry.in_buffer(positions, BOX, REACH)
    distance = geometry.distance(positions, BOX)
    # the mask is the layer widened by the reach: its inner edge at R - d (a slab: half-width - d)
    np.testing.assert_array_equal(acting, (distance > geometry.inner_distance - REACH)
                                  & (distance < geometry.inner_distance + geometry.buffer_width))
    reached_in = acting & (distance < geometry.inner_distance)
    assert reached_in.sum() > 10  # the test sees particles in the reach itself
    assert np.all(forces[~acting] == 0.0) and np.all(np.any(forces[acting] != 0.0, axis=1))
    # both evaluate the same interpolant in double precision: 1e-12 of the largest |F| (7 kJ/mol/nm)
    np.testing.assert_allclose(forces, reference_forces, rtol=0, atol=1e-12 * 7.0)
    assert energy == pytest.approx(reference_energy, abs=1e-10 * 7.0 * len(positions))
    if geometry.periodic_coordinate:
        q = np.mod(positions[acting, 0], BOX[0])
        np.testing.assert_allclose(forces[acting, 0], buffer.force_on(q), rtol=0, atol=1e-12 * 7.0)
    else:
        along = (forces[acting] * (positions[acting] - geometry.center)).sum(axis=1) / distance[acting]
        np.testing.assert_allclose(along, buffer.force_on(distance[acting]), rtol=0, atol=1e-12 * 7.0)


def test_the_scene_takes_the_reach_in_python_and_toml_and_refuses_what_does_not_fit(tmp_path):
    assert sphere_scene().buffer_core_reach == 0.0  # the shell only unless asked
    scene = sphere_scene(buffer_core_reach=3.0 * unit.angstrom)
    assert scene.buffer_core_reach == pytest.approx(0.3, abs=1e-15)
    scene.to_toml(tmp_path / "scene.toml")
    assert "core_reach_nm = 0.3" in (tmp_path / "scene.toml").read_text()
    assert openmm_mpc.Scene.from_toml(tmp_path / "scene.toml").buffer_core_reach == pytest.approx(0.3, abs=1e-15)
    for bad, allowed in ((-0.1, r"within 0 \.\.\. 1.0 nm"), (1.2, r"within 0 \.\.\. 1.0 nm")):
        with pytest.raises(ValueError, match=r"buffer_core_reach: must be " + allowed):
            sphere_scene(buffer_core_reach=bad)
    with pytest.raises(TypeError, match="buffer_core_reach"):
        sphere_scene(buffer_core_reach=0.3 * unit.picosecond)
    with pytest.raises(ValueError, match="buffer_core_reach: the scene has no buffer"):
        sphere_scene(geometry=SphereGeometry(1.0, 0.0), buffer_core_reach=0.3)


def test_a_model_with_a_reach_carries_it_into_its_force_and_through_xml():
    model = openmm_mpc.build_model(sphere_scene(buffer_core_reach=REACH, backend="native", platform="Reference"))
    force = model.buffer_force.force
    assert force.getCoreReach() == REACH
    copy = openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force))
    assert native.as_native(copy).getCoreReach() == REACH


def test_the_switching_shaped_field_keeps_the_step_of_the_force_that_reaches_in():
    box = (6.0, 6.0, 6.0)
    sphere = SphereGeometry(1.2, 0.5).placed(box)
    grid = np.arange(301) * 0.01
    table = 30.0 * np.sin(2.3 * grid) + 5.0
    field = switching_shaped_field(table, grid, sphere, box, core_reach=REACH)
    shell = (grid > 1.2) & (grid < 1.7)
    assert np.all(field[~shell] == 0.0)  # spread along w's slope: in the shell only
    along = np.linspace(1.2 - REACH, 1.7, 20001)
    step = np.trapezoid(np.interp(along, grid, table), along)  # the reach's part included
    # the trapezoid rule on |dw/dr|'s nodes: (π h / b)² / 12 relative, twice that allowed
    assert np.trapezoid(field, grid) == pytest.approx(step, rel=2 * (np.pi * 0.01 / 0.5) ** 2 / 12)
