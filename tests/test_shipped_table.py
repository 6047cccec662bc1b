"""The shipped buffer-force table (openmm_mpc/data/default_buffer_force.csv, the table of
Scene.default_with_buffer_force()) flattens the density: a short run with and without it."""

import shutil

import numpy as np
from openmm import unit

from openmm_mpc import PeriodicBox, Scene, build_model
from openmm_mpc.scene.scene import DEFAULT_BUFFER_FORCE_TABLE


def region_densities(scene, steps=1000, sample_every=50):
    """ρ/ρ0 in the LJ slab, the two buffers and the MPC region, averaged over the second half of a run."""
    simulation = build_model(scene).create_simulation()
    geometry, box_x = scene.geometry, scene.box.lengths[0]
    half, buffer = 0.5 * geometry.atomistic_width, geometry.buffer_width
    widths = np.array([2 * half, 2 * buffer, box_x - 2 * half - 2 * buffer])
    volumes = widths * scene.box.lengths[1] * scene.box.lengths[2]
    samples = []
    for sample in range(steps // sample_every):
        simulation.step(sample_every)
        if sample < steps // sample_every // 2:
            continue
        x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0]
        s = geometry.distance_from_center(x, box_x)
        samples.append([np.sum(s < half), np.sum((s >= half) & (s < half + buffer)), np.sum(s >= half + buffer)])
    return np.mean(samples, axis=0) / volumes / scene.state.number_density


def test_shipped_table_keeps_the_density_flat_where_without_it_the_buffer_empties(tmp_path):
    """The default scene (reference backend, 10 ps from the lattice start), with its y and z edges cut
    from 3.792 to 2.528 nm (4 cells of 0.632 nm, 7.4σ, still > 2 r_c) to cost 1,461 particles instead
    of 3,288: the table is a force along x and the pressure balance it makes is a bulk property,
    independent of the lateral size. (The scene refuses the shipped file itself for a changed box, so
    a copy is used.) Three cells (1.896 nm) were tried first: there the lattice start relaxes more
    slowly, and with the table the slab was still at 0.87–0.93 ρ0 after 10 ps (0.99 after 40 ps).

    Without a table, the buffer's and the slab's higher pressure at ρ0 (the LJ fluid's p against the
    MPC fluid's ideal ρ k_B T) pushes particles out: within these 10 ps, four seeds gave buffer 0.70–0.73,
    slab 0.86–0.89, MPC region 1.16–1.17 ρ0. Asserted: buffer < 0.85 ρ0 and MPC region > 1.08 ρ0.

    With the table, each region must be within 6% of ρ0: the table's own flatness (1.4% in σ/2 bins
    over 5 ns, docs/validation.md §3d; 2–3% for the tables before) plus twice the spread of this
    5-ps average over seeds (four seeds: largest deviation 3.7%, standard deviation ≈ 2%), which is
    dominated by the slow density modes the lattice start excites. A table scaled by 0.75 leaves about a quarter of the depletion and fails (measured:
    buffer 0.936 ρ0)."""
    table = tmp_path / "default_buffer_force.csv"
    shutil.copy(DEFAULT_BUFFER_FORCE_TABLE, table)
    narrow = Scene.default().replace(box=PeriodicBox(11.376, 2.528, 2.528), backend="reference")
    assert narrow.n_particles == 1461
    without = region_densities(narrow)
    flattened = region_densities(narrow.replace(buffer_force_table=str(table)))
    assert without[1] < 0.85 and without[2] > 1.08, without
    np.testing.assert_array_less(np.abs(flattened - 1.0), 0.06)
