"""Pure-LJ NVE: the weighted LJ force with w ≡ 1 conserves energy under Verlet to O(dt²).

The package's own pure-LJ scene path (``fully_atomistic``) uses OpenMM's NonbondedForce cut but not
shifted at r_c, so its total energy jumps by U(r_c) ≈ −0.016 ε whenever a pair crosses the cutoff
(about 3,000 crossings per ps here): its energy fluctuation does not shrink with dt (measured:
0.33 kJ/mol at both 0.01 and 0.005 ps). The weighted force, whose energy w_i w_j [U(r) − U(r_c)] is
continuous, is the one whose energy a test can hold to the integrator's dt² error; with w ≡ 1 it is
plain shifted LJ, i.e. exactly what the LJ region of a coupled scene feels.
"""

import numpy as np
import openmm
from openmm import unit

from openmm_mpc import builder
from openmm_mpc.backends.reference.forces import weighted_lj_force
from conftest import make_scene

KJ = unit.kilojoule_per_mole


def energy_series(scene, positions, velocities, dt, duration, sample_every=0.1):
    """Total and kinetic energy every ``sample_every`` ps of an NVE run of ``duration`` ps."""
    system = builder.build_base_system(scene)
    system.addForce(weighted_lj_force(scene.lennard_jones, np.ones(scene.n_particles)))
    integrator = openmm.VerletIntegrator(dt * unit.picosecond)
    context = openmm.Context(system, integrator, openmm.Platform.getPlatformByName("Reference"))
    context.setPositions(positions)
    context.setVelocities(velocities)
    steps = int(round(sample_every / dt))
    total, kinetic = [], []
    for _ in range(int(round(duration / sample_every))):
        integrator.step(steps)
        state = context.getState(getEnergy=True)
        kinetic.append(state.getKineticEnergy().value_in_unit(KJ))
        total.append(kinetic[-1] + state.getPotentialEnergy().value_in_unit(KJ))
    state = context.getState(getPositions=True, getVelocities=True)
    return np.array(total), np.array(kinetic), state


def test_pure_lj_nve_energy_error_is_small_and_scales_as_dt_squared():
    """188 argon atoms (ρ* = 0.8, 2.1 nm box, r_c = 2.5σ), Reference platform, leapfrog Verlet.

    Bound. Leapfrog conserves a shadow energy H + O(dt²); the reported E (OpenMM takes the kinetic
    energy at the whole step) wanders around it by a term of order K (ω_E dt)²/12, ω_E ≈ 10 rad/ps
    the Einstein frequency of liquid argon: 8e-4 K at dt = 0.01 ps, and its fluctuation is smaller by
    ~1/√N. So σ_E < 8e-4 K is a bound with a factor ~5 of room (measured 1.6e-4 K), which a force
    error of a few per mille would exceed.

    Scaling. Halving dt must divide σ_E by 4 (measured 4.16 from 0.02 to 0.01 ps). The cutoff's force
    jump (0.12 kJ/mol/nm) adds an O(dt) random walk of ~0.02 kJ/mol over 10 ps, a quarter of σ_E at
    0.01 ps, and each σ_E from ~50 correlated samples has a ~10% sampling error, ~15% on the ratio
    (four seeds gave 3.6, 4.2, 4.2, 4.8): ratio in [2.8, 5.7], 2.5 of those errors, which still
    excludes 2 (a first-order error) and 1 (an error that does not depend on dt).
    An energy that is not the integral of the force fails here even where its σ_E is small: the
    unshifted cutoff gives 0.33 kJ/mol (7e-4 K) at every dt, a ratio of ~1.

    Drift (at dt = 0.01 ps). A linear fit to E over 10 ps: no systematic drift beyond the fit's noise
    (σ_E √(12/n_eff), n_eff ≈ 20 independent samples: ≈ 0.06 kJ/mol) and the cutoff's random walk
    (≈ 0.02 kJ/mol): < 5e-4 K (0.22 kJ/mol), measured 0.05 kJ/mol.
    """
    scene = make_scene(box=(2.1, 2.1, 2.1), atomistic_width=2.1, buffer_width=0.0, thermostat=False,
                       platform="Reference")
    assert scene.n_particles == 188
    positions, velocities = builder.initial_state(scene)
    # Melt the lattice first (2 ps); both runs then start from the same liquid state.
    _, _, start = energy_series(scene, positions, velocities, 0.02, 2.0, sample_every=2.0)
    start_positions, start_velocities = start.getPositions(), start.getVelocities()
    spreads = {}
    for dt in (0.02, 0.01):
        total, kinetic, _ = energy_series(scene, start_positions, start_velocities, dt, 10.0)
        spreads[dt] = total.std()
    drift = np.polyfit(np.arange(total.size), total, 1)[0] * total.size
    assert abs(drift) < 5e-4 * kinetic.mean()
    assert spreads[0.01] < 8e-4 * kinetic.mean()
    assert 2.8 < spreads[0.02] / spreads[0.01] < 5.7
