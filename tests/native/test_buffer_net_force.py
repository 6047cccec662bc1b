"""The buffer force without a net push (``BufferForce.setRemoveNetForce``, ``FollowAtoms(remove_buffer_net_force)``).

The layer's mean force is subtracted from each of its particles: the forces on the layer then sum
to zero (rounding: the CPU sums doubles, ~1e-13 of the layer's forces; the device sums fixed-point
integers, so its residual is the integer division's, at most one 2⁻³² unit per particle and axis),
every layer particle is shifted by the same vector, particles outside the layer feel nothing, and
the energy is the table's. The OpenCL kernel equals the CPU's within three fixed-point units per
component (the force and the mean are each rounded to 2⁻³² once, and the CPU's doubles differ from
the device's by far less).
"""

import numpy as np
import openmm
import pytest

import openmm_mpc
from openmm_mpc import FollowAtoms, SlabGeometry, SphereGeometry

native = pytest.importorskip("openmm_mpc.backends.native")
if not native.is_available():
    pytest.skip(f"native plugin not built: {native.import_error()}", allow_module_level=True)

from native_helpers import fluid, make_system, opencl_device  # noqa: E402,F401 - opencl_device: the fixture

BOX = np.array([4.9, 4.9, 4.9])
FIXED_POINT = 2.0**-32
GEOMETRIES = {"sphere": SphereGeometry(1.0, 0.7).placed(BOX), "slab": SlabGeometry(1.4, 0.7).placed(BOX)}


def table():
    nodes = np.arange(201)
    return np.linspace(-3.0, 5.0, nodes.size) * (1.0 + 0.5 * np.sin(nodes))  # uneven, nonzero across both layers


def forces_and_energy(geometry, remove, platform="CPU"):
    positions, _, masses = fluid(BOX, n_per_cell=5, seed=3)
    positions = np.mod(positions, BOX).astype(np.float32).astype(float)  # both platforms see the same layer
    force = native.buffer_force(table(), geometry, remove_net_force=remove)
    properties = {"Precision": "double"} if platform == "OpenCL" else {}
    context = openmm.Context(make_system(masses, BOX, [force]), openmm.VerletIntegrator(0.001),
                             openmm.Platform.getPlatformByName(platform), properties)
    context.setPositions(positions)
    state = context.getState(getForces=True, getEnergy=True)
    return (state.getForces(asNumpy=True).value_in_unit(openmm.unit.kilojoule_per_mole / openmm.unit.nanometer),
            state.getPotentialEnergy().value_in_unit(openmm.unit.kilojoule_per_mole), positions)


@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_no_net_force_and_one_shift_for_the_layer(name):
    geometry = GEOMETRIES[name]
    plain, energy, positions = forces_and_energy(geometry, False)
    removed, energy_removed, _ = forces_and_energy(geometry, True)
    depth = geometry.distance(positions, BOX) - geometry.inner_distance  # the plugin's test: 0 < depth < buffer width
    layer = (depth > 0) & (depth < geometry.buffer_width)
    scale = np.abs(plain).max() * layer.sum()
    assert np.linalg.norm(plain.sum(0)) > 1.0  # the table pushes this layer: there is a net force to remove
    assert np.all(np.abs(removed.sum(0)) <= 1e-12 * scale)
    shift = removed[layer] - plain[layer]
    assert np.allclose(shift, shift[0], rtol=0, atol=1e-12 * np.abs(plain).max())
    assert np.allclose(shift[0], -plain.sum(0) / layer.sum(), rtol=1e-12, atol=0)
    assert np.all(removed[~layer] == 0.0)
    assert energy_removed == energy


@pytest.mark.usefixtures("opencl_device")
@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_opencl_kernel_matches_the_cpu(name):
    geometry = GEOMETRIES[name]
    cpu, energy, _ = forces_and_energy(geometry, True)
    device, device_energy, _ = forces_and_energy(geometry, True, platform="OpenCL")
    layer = np.abs(cpu).sum(1) > 0
    assert np.max(np.abs(device - cpu)) <= 3 * FIXED_POINT
    assert np.all(np.abs(device.sum(0)) <= layer.sum() * FIXED_POINT)
    assert device_energy == pytest.approx(energy, rel=1e-12)


def test_flag_survives_xml_and_is_off_by_default():
    force = native.buffer_force(table(), GEOMETRIES["sphere"])
    assert not force.getRemoveNetForce()
    force.setRemoveNetForce(True)
    copy = openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force))
    assert native.as_native(copy).getRemoveNetForce()


def test_scene_option_reaches_the_native_force_and_the_reference_backend_refuses(tmp_path):
    scene = openmm_mpc.Scene.formula_matched().replace(
        box=openmm_mpc.PeriodicBox(4.9, 4.9, 4.9), geometry=SphereGeometry(1.0, 0.7),
        region_change=FollowAtoms(atoms=[0], interval=10, remove_buffer_net_force=True))
    scene.to_toml(tmp_path / "scene.toml")
    assert openmm_mpc.Scene.from_toml(tmp_path / "scene.toml").region_change == scene.region_change
    assert not FollowAtoms(atoms=[0]).remove_buffer_net_force  # off unless asked for
    model = openmm_mpc.build_model(scene.replace(backend="native"))
    assert model.buffer_force.force.getRemoveNetForce()
    with pytest.raises(ValueError, match="region_change.remove_buffer_net_force"):
        openmm_mpc.build_model(scene.replace(backend="reference"))
