"""``indindo simulate``: the memory it needs is checked before it starts; its outputs."""

import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from indindo.analysis.campaign.limits import signal_floats
from indindo.analysis.cli import main
from indindo.analysis.commands.simulate import simulate_memory
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS
from indindo.diagrams import registry
from indindo.diagrams.fast import simulate_fast
from indindo.diagrams.metrics import rms_wrench_difference


def test_a_horizon_too_long_for_memory_is_refused(capsys):
    code = main(["simulate", "--duration", "1e4"])
    assert code == 2 and "--duration" in capsys.readouterr().err


def test_the_refusal_is_one_line_with_the_estimate(capsys):
    main(["simulate", "--duration", "1e4"])
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and " GB of memory for 2 runs x 100000000 steps" in err[0]


def test_the_estimate_counts_both_recorded_trajectories():
    # closed form: every step of two runs, every signal, 8 bytes each
    n = 10**8
    assert simulate_memory(n, "fast") >= 2 * n * signal_floats(("indi", "ndi_ndo")) * 8


def test_the_estimate_counts_every_chosen_controllers_trajectory():
    # five recorded runs of the largest loop against two
    n, five = 10**8, registry.keys()
    assert simulate_memory(n, "fast", five) >= len(five) * n * signal_floats(five) * 8


def test_the_estimate_bounds_the_measured_peak_within_half():
    settings = replace(DEFAULT_SETTINGS, duration=2.0)
    simulate_fast("indi", CASES["bad_sensors"], replace(settings, duration=0.01))  # JIT
    tracemalloc.start()
    try:
        runs = [simulate_fast(c, CASES["bad_sensors"], settings) for c in ("indi", "ndi_ndo")]
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = simulate_memory(settings.n_steps, "fast")
    assert len(runs) == 2 and peak <= estimate <= 1.5 * peak


def test_a_lower_memory_limit_is_obeyed(capsys):
    code = main(["simulate", "--duration", "0.01", "--max-memory-gb", "1e-6"])
    assert code == 2 and "--max-memory-gb" in capsys.readouterr().err


def test_a_non_positive_memory_limit_is_refused(capsys):
    code = main(["simulate", "--duration", "0.01", "--max-memory-gb", "0"])
    assert code == 2 and "--max-memory-gb" in capsys.readouterr().err


def test_a_negative_seed_is_refused(capsys):
    code = main(["simulate", "--duration", "0.01", "--seed", "-1"])
    assert code == 2 and "--seed" in capsys.readouterr().err


def test_out_holds_both_trajectories_and_no_temporary_file(tmp_path, capsys):
    main(["simulate", "--duration", "0.01", "--out", str(tmp_path)])
    with np.load(tmp_path / "nominal.npz") as data:
        shapes = (data["t"].shape, data["indi_w"].shape, data["ndi_ndo_w"].shape)
    assert ([p.name for p in tmp_path.iterdir()], shapes) == (
        ["nominal.npz"], ((100,), (100, 6), (100, 6)))


def test_a_horizon_before_the_steady_state_window_says_why_it_is_empty(capsys):
    main(["simulate", "--duration", "0.01"])
    assert "rms_p_ss and rms_R_ss are NaN" in capsys.readouterr().out


@pytest.mark.parametrize("engine", ["fast", "control"])
def test_the_estimate_grows_linearly_with_the_horizon(engine):
    a, b = simulate_memory(10**6, engine), simulate_memory(2 * 10**6, engine)
    assert b == pytest.approx(2 * a, rel=0.01)


def test_every_chosen_controller_gets_a_metrics_line(capsys):
    main(["simulate", "--duration", "0.01", "--controllers", "ndi,indi,ndi_eso"])
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out[1:4]] == ["ndi", "indi", "ndi_eso"]


def test_rms_dw_is_printed_against_the_reference_for_every_other_controller(capsys):
    main(["simulate", "--case", "bad_sensors", "--duration", "0.01",
          "--controllers", "indi,ndi,ndi_mbo", "--reference", "ndi"])
    lines = [ln.split() for ln in capsys.readouterr().out.splitlines() if "rms_dw" in ln]
    assert [(ln[1], ln[3]) for ln in lines] == [("indi", "ndi"), ("ndi_mbo", "ndi")]


def test_the_printed_rms_dw_is_the_recorded_runs(capsys):
    # independent: the two runs recorded by the fast engine, RMS of the wrench difference
    settings = replace(DEFAULT_SETTINGS, duration=0.01)
    index = 5  # combined_stress, row 6 of Table IV
    w = [simulate_fast(c, CASES["combined_stress"], settings, case_index=index)["w"]
         for c in ("indi", "ndi_mbo")]
    main(["simulate", "--case", "combined_stress", "--duration", "0.01",
          "--controllers", "indi,ndi_mbo"])
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "rms_dw" in ln)
    assert float(line.split("=")[1]) == pytest.approx(rms_wrench_difference(*w), rel=1e-4)


def test_an_unknown_controller_is_one_line_naming_it(capsys):
    code = main(["simulate", "--duration", "0.01", "--controllers", "indi,pid"])
    err = capsys.readouterr().err.splitlines()
    assert (code, len(err), "'pid'" in err[0]) == (2, 1, True)


def test_out_holds_every_chosen_trajectory(tmp_path, capsys):
    main(["simulate", "--duration", "0.01", "--controllers", "ndi,ndi_eso",
          "--out", str(tmp_path)])
    with np.load(tmp_path / "nominal.npz") as data:
        assert (data["ndi_w"].shape, data["ndi_eso_w"].shape) == ((100, 6), (100, 6))
