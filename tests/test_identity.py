"""The identities' answers to the model (has_lj, has_mpc, weights_fixed, has_buffer, w and its updates)."""

import numpy as np
import pytest

from openmm_mpc import ConstantIdentity, PositionIdentity, RandomWalkIdentity, RunSettings, SlabGeometry
from openmm_mpc.physics.identity import identity_from_dict

BOX_X = 11.2
BOX = (BOX_X, 3.5, 3.5)
COUPLED = SlabGeometry(2.1, 1.4).placed(BOX)       # LJ slab, buffers, MPC outside
PURE_MPC = SlabGeometry(0.0, 0.0).placed(BOX)      # w = 0 everywhere
PURE_LJ = SlabGeometry(BOX_X, 0.0).placed(BOX)     # the slab fills the box: w = 1 everywhere
NO_BUFFER = SlabGeometry(2.1, 0.0).placed(BOX)     # LJ and MPC, a step between them


def answers(identity, geometry):
    return (identity.has_lj(geometry, BOX), identity.has_mpc(geometry, BOX),
            identity.weights_fixed(geometry, BOX), identity.has_buffer(geometry))


@pytest.mark.parametrize("geometry, expected", [
    (COUPLED, (True, True, False, True)),     # particles cross the buffer: w changes with x
    (PURE_MPC, (False, True, True, False)),   # nobody feels LJ; w ≡ 0 for ever
    (PURE_LJ, (True, False, True, False)),    # no cell collides; w ≡ 1 for ever
    (NO_BUFFER, (True, True, False, False)),  # w jumps 1 ↔ 0 at the edge: not fixed, but no buffer
])
def test_position_identity_answers_from_the_geometry(geometry, expected):
    assert answers(PositionIdentity(), geometry) == expected


def test_position_identity_weights_are_w_of_x_refreshed_at_the_run_interval():
    identity = PositionIdentity()
    positions = np.array([[5.6, 1.0, 1.0], [5.6 + 1.75, 0.0, 0.0], [0.1, 0.0, 0.0]])
    np.testing.assert_allclose(identity.initial_weights(positions, COUPLED, BOX, 1), [1.0, 0.5, 0.0], atol=1e-15)
    np.testing.assert_array_equal(identity.next_weights(None, positions, COUPLED, BOX, 1, 5),
                                  identity.initial_weights(positions, COUPLED, BOX, 1))
    assert identity.weight_update_interval(RunSettings(weight_refresh_interval=7)) == 7
    assert not identity.per_particle


@pytest.mark.parametrize("weight, has_lj, has_mpc", [(0.0, False, True), (0.4, True, True), (1.0, True, False)])
def test_constant_identity_ignores_the_geometry(weight, has_lj, has_mpc):
    identity = ConstantIdentity(weight)
    for geometry in (COUPLED, PURE_MPC, PURE_LJ):
        assert answers(identity, geometry) == (has_lj, has_mpc, True, False)  # fixed, never a buffer
    assert identity.weight_update_interval(RunSettings()) is None  # nothing to refresh
    np.testing.assert_array_equal(identity.initial_weights(np.zeros((3, 3)), COUPLED, BOX, 1), [weight] * 3)


def test_random_walk_identity_walks_reproducibly_and_stays_in_the_unit_interval():
    identity = RandomWalkIdentity(0.3, update_interval=4)
    assert answers(identity, PURE_MPC) == (True, True, False, False)  # w may go anywhere in [0, 1]
    assert identity.weight_update_interval(RunSettings()) == 4
    start = identity.initial_weights(np.zeros((2000, 3)), COUPLED, BOX, seed=9)
    assert 0.0 <= start.min() and start.max() <= 1.0 and abs(start.mean() - 0.5) < 0.05  # uniform: σ_mean = 0.0065
    walked = identity.advance(start, seed=9, update_index=3)
    np.testing.assert_array_equal(walked, identity.next_weights(start, None, COUPLED, BOX, 9, 3))  # pure
    assert 0.0 <= walked.min() and walked.max() <= 1.0 and np.any(walked != start)
    fixed = RandomWalkIdentity(0.3, initial_weight=0.25).initial_weights(np.zeros((3, 3)), COUPLED, BOX, 9)
    np.testing.assert_array_equal(fixed, [0.25] * 3)


def test_identities_round_trip_through_their_mode_table():
    for identity in (PositionIdentity(), ConstantIdentity(0.5), RandomWalkIdentity(0.05, 2, 0.3),
                     RandomWalkIdentity(0.1)):
        assert identity_from_dict(identity.to_dict()) == identity
    assert identity_from_dict({}) == PositionIdentity()  # the default mode
    assert RandomWalkIdentity(0.1).to_dict() == {"mode": "random_walk", "step_size": 0.1, "update_interval": 1}
    with pytest.raises(ValueError, match="^identity.mode:"):
        identity_from_dict({"mode": "teleport"})
    with pytest.raises(ValueError, match="^step_size:"):
        RandomWalkIdentity(1.5)
