"""validation/pool_vacf_tails.py pools independent VACF runs; fed made-up runs whose answers are known.

The runs themselves take an hour each; here each made-up run's blocks are the periodic-box
transverse-mode tail of a chosen D and ν (exactly −1.5 after the k = 0 term is added back, to 10⁻³
in this window and box) plus independent noise.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from openmm_mpc.transport.tails import periodic_box_tail

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "validation"))
pool = pytest.importorskip("pool_vacf_tails")

BOX, N, D, NU = 13.904, 54027, 0.004, 0.18
TIMES = np.round(np.arange(0.0, 25.0001, 0.1), 6)


def write_run(directory, seed, noise, scale=1.0, window=(8.0, 20.0), sampled_ps=500.0):
    rng = np.random.default_rng(seed)
    tail = scale * periodic_box_tail(TIMES[1:], D, NU, (BOX,) * 3, N)
    blocks = np.array([np.concatenate([[1.0], tail + rng.normal(0.0, noise, tail.size)]) for _ in range(10)])
    record = {"system": "random_walk", "scene": "default", "box_nm": [BOX] * 3, "n_particles": N,
              "fit_window_ps": list(window), "sample_interval_ps": 0.1, "collision": {"cell_size": 0.632},
              "seed": seed, "sampled_ps": sampled_ps, "n_blocks": 10, "temperature_K": 154.5,
              "D_nm2_per_ps": D, "nu_nm2_per_ps": NU, "nu_error": 0.05, "exponent": None}
    path = os.path.join(directory, f"run{seed}.json")
    with open(path, "w") as stream:
        json.dump([record], stream)
    np.savez(os.path.join(directory, f"run{seed}_curves.npz"), random_walk_t=TIMES, random_walk_blocks=blocks)
    return path


def test_pooled_blocks_are_the_length_weighted_mean_and_its_standard_error(tmp_path):
    runs = [pool.load_run(write_run(tmp_path, seed, 1e-4, sampled_ps=ps)) for seed, ps in ((1, 500.0), (2, 1500.0))]
    curve, error = pool.pooled_curve(runs)
    blocks = np.concatenate([run["blocks"] for run in runs])
    weights = np.repeat([50.0, 150.0], 10)
    assert np.allclose(curve, weights @ blocks / weights.sum(), rtol=0, atol=1e-15)
    # all blocks of equal length: the plain standard error of the mean
    equal = [pool.load_run(write_run(tmp_path, seed, 1e-4)) for seed in (3, 4)]
    curve, error = pool.pooled_curve(equal)
    blocks = np.concatenate([run["blocks"] for run in equal])
    assert np.allclose(error, blocks.std(0, ddof=1) / np.sqrt(20), rtol=1e-9, atol=0)


def test_pooling_recovers_the_exponent_and_amplitude_it_was_given(tmp_path):
    # noise 1e-4 per block and lag, 60 blocks: the fit's error on p is about 0.02, so 0.06 is 3 errors
    paths = [write_run(tmp_path, seed, 1e-4, scale=0.7) for seed in range(6)]
    out, figure = tmp_path / "pooled.json", tmp_path / "pooled.png"
    done = subprocess.run([sys.executable, "pool_vacf_tails.py", *paths, "--out", str(out), "--figure", str(figure)],
                          cwd=os.path.join(ROOT, "validation"), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(out.read_text())[0]
    assert result["exponent"] == pytest.approx(-1.5, abs=0.06)
    assert 0.005 < result["exponent_error_blocks"] < 0.06  # the jackknife sees the noise, not more
    assert result["amplitude_over_periodic_prediction"] == pytest.approx(0.7, abs=0.02)
    assert result["exponent_pass"] and not result["amplitude_pass"]  # a tail 30% low fails the 20% criterion
    assert figure.stat().st_size > 10_000


def test_runs_of_different_set_ups_are_refused_in_one_line(tmp_path):
    paths = [write_run(tmp_path, 1, 1e-4), write_run(tmp_path, 2, 1e-4), write_run(tmp_path, 3, 1e-4, window=(5.0, 12.0))]
    done = subprocess.run([sys.executable, "pool_vacf_tails.py", *paths, "--out", str(tmp_path / "p.json"),
                           "--figure", str(tmp_path / "p.png")], cwd=os.path.join(ROOT, "validation"),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode != 0
    assert done.stderr.strip() == "runs: they differ in fit_window_ps; pool only runs of one set-up"


def test_a_later_window_refits_runs_made_with_another_one(tmp_path):
    # runs made with 8-20 ps and with 12-25 ps pooled in 12-25 ps: the transverse tail there is -1.500
    # (to 2e-3, this box); noise 1e-4 over 60 blocks puts the fit's error near 0.03, so 0.1 is 3 errors
    paths = [write_run(tmp_path, seed, 1e-4, window=(8.0, 20.0) if seed < 3 else (12.0, 25.0)) for seed in range(6)]
    out = tmp_path / "pooled.json"
    command = [sys.executable, "pool_vacf_tails.py", *paths, "--out", str(out), "--figure", str(tmp_path / "p.png")]
    done = subprocess.run(command + ["--fit-window", "12", "25"], cwd=os.path.join(ROOT, "validation"),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(out.read_text())[0]
    assert result["fit_window_ps"] == [12.0, 25.0]
    assert result["runs_fit_windows_ps"] == [[8.0, 20.0], [12.0, 25.0]]
    assert result["exponent"] == pytest.approx(-1.5, abs=0.1)
    # each run alone, in the same window: 10 blocks, errors about sqrt(6) larger, so 0.25 is about 3 of them
    assert [fit["fit_window_ps"] for fit in result["per_run_exponents_in_window"]] == [[12.0, 25.0]] * 6
    assert all(fit["exponent"] == pytest.approx(-1.5, abs=0.25) for fit in result["per_run_exponents_in_window"])
    beyond = subprocess.run(command[:-4] + ["--out", str(tmp_path / "q.json"), "--figure", str(tmp_path / "q.png"),
                                            "--fit-window", "12", "30"],
                            cwd=os.path.join(ROOT, "validation"), capture_output=True, text=True, timeout=120)
    assert beyond.returncode != 0
    assert beyond.stderr.strip().startswith("--fit-window: START and END must satisfy")
