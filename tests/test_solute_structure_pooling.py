"""validation/solute_structure.py pools independent runs: the mean D_com and its error over runs.

The script's runs take minutes; these tests feed its pooling made-up runs whose answers are known.
"""

import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "validation"))
solute_structure = pytest.importorskip("solute_structure")


def made_up_run(kind, seed, d, follow_interval=10, integrator=None, blocks=None, ps=2000.0):
    run = {"kind": kind, "seed": seed, "follow_interval": follow_interval if kind == "coupled" else None,
           "sampled_ps": ps, "com_D_corrected_nm2_per_ps": d, "radius_of_gyration_nm": 0.6,
           "mean_square_end_to_end_nm2": 2.6, "yeh_hummer_correction_nm2_per_ps": 2.5e-4}
    if integrator:
        run["integrator"] = integrator
    if blocks is not None:
        run["com_D_blocks_nm2_per_ps"] = blocks
    return run


def test_runs_pool_into_their_mean_with_the_standard_error_of_their_spread():
    d = [2.0e-3, 2.4e-3, 1.8e-3]
    runs = [made_up_run("coupled", seed, value, blocks=[value] * 5) for seed, value in zip((1, 2, 3), d)]
    runs.append(made_up_run("atomistic", 1, 1.3e-3))
    pooled = solute_structure.combined(runs)
    coupled = pooled["coupled, following every 10 steps"]
    assert coupled["runs"] == 3
    assert coupled["com_D_corrected_nm2_per_ps"] == pytest.approx(np.mean(d), rel=1e-12)  # equal lengths: plain mean
    assert coupled["com_D_error_over_runs"] == pytest.approx(np.std(d, ddof=1) / np.sqrt(3), rel=1e-12)
    # 15 blocks, five copies of each run's value: their standard error is the runs' spread over √15
    assert coupled["com_D_error_over_blocks"] == pytest.approx(np.std(np.repeat(d, 5), ddof=1) / np.sqrt(15), rel=1e-12)
    assert pooled["atomistic"]["com_D_error_over_runs"] is None  # one run has no spread


def test_a_run_without_an_integrator_field_pools_with_the_streaming_runs_and_a_verlet_run_apart():
    runs = [made_up_run("coupled", 7, 2.0e-3), made_up_run("coupled", 8, 3.0e-3, integrator="MPCStreamingIntegrator"),
            made_up_run("coupled", 9, 5.0e-3, integrator="VerletIntegrator"),
            made_up_run("coupled", 9, 1.0e-3, follow_interval=0)]
    pooled = solute_structure.combined(runs)
    assert pooled["coupled, following every 10 steps"]["com_D_corrected_nm2_per_ps"] == pytest.approx(2.5e-3, rel=1e-12)
    assert pooled["coupled, following every 10 steps, Verlet"]["runs"] == 1
    assert pooled["coupled, region fixed"]["com_D_corrected_nm2_per_ps"] == pytest.approx(1.0e-3, rel=1e-12)


def test_a_refit_over_stored_msds_gives_back_a_straight_line_slope():
    lags = np.arange(10.0, 101.0, 5.0)
    runs = []
    for seed, d in ((1, 1.0e-3), (2, 1.4e-3)):
        run = made_up_run("atomistic", seed, d + 2.5e-4)
        run["com_msd_lags_ps"], run["com_msd_nm2"] = lags.tolist(), (6 * d * lags + 0.05).tolist()
        runs.append(run)
    numbers = solute_structure.refitted(runs, (10.0, 25.0))["atomistic"]
    assert numbers["runs"] == 2
    assert numbers["com_D_corrected_nm2_per_ps"] == pytest.approx(1.2e-3 + 2.5e-4, rel=1e-9)  # slope/6 + the correction
    assert numbers["com_D_error_over_runs"] == pytest.approx(0.2e-3, rel=1e-9)  # std of (1.0, 1.4) over √2


def test_runs_with_the_motion_correction_pool_apart_from_those_without():
    plain = made_up_run("coupled", 1, 2.0e-3)
    plain["buffer_net_force_removed"] = True  # a run from before the option: no field, no correction
    corrected = [dict(made_up_run("coupled", seed, d), buffer_net_force_removed=True, buffer_motion_correction_ps=0.4)
                 for seed, d in ((1, 1.2e-3), (2, 1.6e-3))]
    pooled = solute_structure.combined([plain] + corrected)
    name = "coupled, following every 10 steps, buffer net force removed"
    assert pooled[name]["runs"] == 1
    assert pooled[name + ", motion correction 0.4 ps"]["com_D_corrected_nm2_per_ps"] == pytest.approx(1.4e-3, rel=1e-12)


def test_runs_with_the_centre_of_mass_tethered_pool_apart_from_the_fixed_region_without_it():
    fixed = made_up_run("coupled", 1, 1.0e-3, follow_interval=0)
    tethered = [dict(made_up_run("coupled", seed, d, follow_interval=0), com_tether_kJ_per_mol_nm2=50.0)
                for seed, d in ((1, 0.2e-3), (2, 0.4e-3))]
    pooled = solute_structure.combined([fixed] + tethered)
    assert pooled["coupled, region fixed"]["runs"] == 1
    name = "coupled, region fixed, centre of mass tethered (50 kJ/mol/nm2)"
    assert pooled[name]["com_D_corrected_nm2_per_ps"] == pytest.approx(0.3e-3, rel=1e-12)
    assert pooled[name]["com_tether_kJ_per_mol_nm2"] == 50.0


def test_runs_in_a_larger_sphere_pool_apart_and_the_earliest_runs_without_a_radius_pool_with_the_example():
    earliest = made_up_run("coupled", 1, 2.0e-3)  # recorded no radius: the example's 2.0 nm
    example = dict(made_up_run("coupled", 2, 1.0e-3), atomistic_radius_nm=2.0)
    larger = dict(made_up_run("coupled", 3, 3.0e-3), atomistic_radius_nm=2.5)
    pooled = solute_structure.combined([earliest, example, larger])
    assert pooled["coupled, following every 10 steps"]["com_D_corrected_nm2_per_ps"] == pytest.approx(1.5e-3, rel=1e-12)
    assert pooled["coupled, following every 10 steps, R = 2.5 nm"]["runs"] == 1


def test_runs_with_different_tables_pool_apart_even_under_one_file_name(tmp_path):
    # two tables with the same name and settings but different numbers: their digests differ
    first, second = tmp_path / "a" / "table.csv", tmp_path / "b" / "table.csv"
    for path, value in ((first, "1.0"), (second, "2.0")):
        path.parent.mkdir()
        path.write_text(f"# r_nm,energy_kJ_per_mol\n2.0,{value}\n")
    runs = [dict(made_up_run("coupled", seed, d), buffer_force_table="table.csv",
                 buffer_force_table_sha256=solute_structure.table_digest(str(path)))
            for seed, d, path in ((1, 1.0e-3, first), (2, 3.0e-3, first), (3, 5.0e-3, second))]
    runs.append(dict(made_up_run("coupled", 4, 6.0e-3), buffer_force_table="table.csv"))  # before the digest: by name
    runs.append(made_up_run("coupled", 5, 7.0e-3))  # before the name was recorded: by the other settings
    pooled = solute_structure.combined(runs)
    assert len(pooled) == 4
    assert pooled["coupled, following every 10 steps, table table.csv"]["runs"] == 1
    digest = solute_structure.table_digest(str(first))
    assert len(digest) == 16 and digest != solute_structure.table_digest(str(second))
    numbers = pooled[f"coupled, following every 10 steps, table {digest}"]
    assert numbers["runs"] == 2 and numbers["com_D_corrected_nm2_per_ps"] == pytest.approx(2.0e-3, rel=1e-12)
    assert pooled["coupled, following every 10 steps"]["runs"] == 1


def test_runs_with_other_thermostat_passes_pool_apart_and_older_runs_without_the_field_stay_together():
    runs = [made_up_run("coupled", 11, 1.0e-3), made_up_run("coupled", 12, 3.0e-3)]
    for seed, d in ((11, 2.0e-3), (12, 4.0e-3)):
        runs.append(dict(made_up_run("coupled", seed, d), thermostat_passes_between_collisions=13))
    pooled = solute_structure.combined(runs)
    assert pooled["coupled, following every 10 steps"]["com_D_corrected_nm2_per_ps"] == pytest.approx(2.0e-3, rel=1e-12)
    passes = pooled["coupled, following every 10 steps, 13 thermostat passes"]
    assert passes["runs"] == 2 and passes["com_D_corrected_nm2_per_ps"] == pytest.approx(3.0e-3, rel=1e-12)
