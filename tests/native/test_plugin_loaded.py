"""Where the plugin is required (OPENMM_MPC_REQUIRE_NATIVE=1, as CI sets), it must import."""

import os

import pytest

REQUIRE_NATIVE = os.environ.get("OPENMM_MPC_REQUIRE_NATIVE", "") not in ("", "0")


@pytest.mark.skipif(not REQUIRE_NATIVE, reason="OPENMM_MPC_REQUIRE_NATIVE is not set: the plugin is optional")
def test_plugin_is_available_when_required():
    from openmm_mpc.backends import native

    assert native.is_available(), f"the native plugin does not load: {native.import_error()}"


@pytest.mark.skipif(not REQUIRE_NATIVE, reason="OPENMM_MPC_REQUIRE_NATIVE is not set: the plugin is optional")
def test_serialization_proxies_registered_by_the_library():
    """The library registers its XmlSerializer proxies itself (static initializer), not the Python wrapper."""
    import openmm

    from openmm_mpc.backends import native

    force = native.BufferForce([1.0, 2.0, 3.0], 2.0, 1.0, 0.5)
    copy = native.as_native(openmm.XmlSerializer.deserialize(openmm.XmlSerializer.serialize(force)))
    assert list(copy.getTable()) == [1.0, 2.0, 3.0]
    assert (copy.getSlabCenter(), copy.getAtomisticWidth(), copy.getBufferWidth()) == (2.0, 1.0, 0.5)
