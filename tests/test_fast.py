"""The fast engine against the python-control diagrams (the reference engine)."""

import math

import numpy as np
import pytest

import subprocess
import sys

from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES, Case
from indindo.diagrams import registry
from indindo.diagrams.fast import N_EXO, Lane, fast_step, lane_layout, run_lanes, simulate_fast
from indindo.diagrams.loops import loop_initial_state, make_loop
from indindo.diagrams.simulate import simulate_control

N_AGREE = 500  # 0.05 s
RTOL = 1e-9    # relative agreement at every step
CONTROLLERS = registry.keys()  # every registered law


def _rel_err(a, b):
    scale = np.maximum(np.abs(a), np.abs(b))
    return np.max(np.abs(a - b) / np.where(scale > 1e-12, scale, 1.0))


@pytest.fixture(scope="module", params=[(i, c) for i, c in enumerate(PAPER_CASES)],
                ids=[c.name for c in PAPER_CASES])
def engine_pair(request):
    index, case = request.param
    out = {}
    for controller in CONTROLLERS:
        out[controller] = (
            simulate_control(controller, case, DEFAULT_SETTINGS, case_index=index,
                             n_steps=N_AGREE),
            simulate_fast(controller, case, DEFAULT_SETTINGS, case_index=index,
                          n_steps=N_AGREE))
    return out


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("signal", ["w", "p", "R"])
def test_fast_engine_equals_control_engine(engine_pair, controller, signal):
    control_run, fast_run = engine_pair[controller]
    assert _rel_err(control_run[signal], fast_run[signal]) <= RTOL


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_recorded_signal_agrees_between_engines(engine_pair, controller):
    control_run, fast_run = engine_pair[controller]
    assert max(_rel_err(control_run[k], fast_run[k]) for k in control_run.signals) <= RTOL


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_fast_run_records_the_loop_outputs(engine_pair, controller):
    control_run, fast_run = engine_pair[controller]
    assert list(fast_run.signals) == list(control_run.signals)


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("sync", [True, False])
def test_lane_layout_is_the_loop_state_layout(controller, sync):
    settings = DEFAULT_SETTINGS.with_options(synchronize=sync)
    loop = make_loop(controller, settings, PAPER_CASES[0])
    sizes = [(b.name, b.nstates) for b in loop.syslist if b.nstates]
    layout = lane_layout(controller, settings)
    assert [(n, s.stop - s.start) for n, s in layout.blocks.items()] == sizes


def test_mixed_batch_lane_equals_the_lane_alone():
    # lanes are grouped by law; grouping must not change a lane's numbers
    case = PAPER_CASES[5]
    batch = [Lane(c, case, 5, r, seed=2) for r in range(2) for c in CONTROLLERS]
    full = run_lanes(batch, DEFAULT_SETTINGS, n_steps=1500)
    alone = [run_lanes([ln], DEFAULT_SETTINGS, n_steps=1500).metrics[0] for ln in batch]
    assert full.metrics == alone


def test_every_controller_is_paired_with_the_reference():
    case = PAPER_CASES[2]
    lanes = [Lane(c, case, 2, 0) for c in CONTROLLERS]
    res = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=20)
    assert list(res.pair_rms_dw) == [(0, i) for i in range(1, len(lanes))]


def test_pair_rms_dw_is_the_recorded_wrench_difference():
    case = PAPER_CASES[4]
    lanes = [Lane("ndi", case, 4, 0, record=True), Lane("indi", case, 4, 0, record=True)]
    res = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=800, reference="ndi")
    dw = res.runs[0]["w"] - res.runs[1]["w"]
    expected = np.sqrt(np.mean(np.sum(dw ** 2, axis=1)))
    assert res.pair_rms_dw[(0, 1)] == pytest.approx(expected, rel=1e-12)


def test_unknown_reference_is_rejected():
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        run_lanes([Lane("indi", PAPER_CASES[0])], DEFAULT_SETTINGS, n_steps=10,
                  reference="pid")


def test_compiled_kernels_load_from_the_disk_cache():
    # a fresh process finds every registered law's lane-by-lane kernel in numba's cache
    code = (
        "from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES\n"
        "from indindo.diagrams import fast, registry\n"
        "lanes = [fast.Lane(k, PAPER_CASES[0]) for k in registry.keys()]\n"
        "fast.run_lanes(lanes, DEFAULT_SETTINGS, n_steps=2, lane_blocks=False)\n"
        "a = [fast.engine(e).advance.stats for e in registry.entries()]\n"
        "print(sum(sum(s.cache_misses.values()) for s in a),"
        " sum(sum(s.cache_hits.values()) for s in a))\n")

    def misses_and_hits():
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)
        return out.stdout.split()

    misses_and_hits()  # fills the cache if this test runs first
    assert misses_and_hits() == ["0", str(len(CONTROLLERS))]


def test_fast_step_equals_python_control_update_for_unsynchronised_indi():
    settings = DEFAULT_SETTINGS.with_options(synchronize=False)
    case = PAPER_CASES[5]
    loop = make_loop("indi", settings, case)
    rng = np.random.default_rng(3)
    exo = np.concatenate([[3.0, 2.0, 0.5], rng.normal(size=6), rng.normal(size=6) * 0.05,
                          np.zeros(N_EXO - 15)])  # no pose noise: the option is off
    x = loop_initial_state(loop, settings, case, exo[0:3], exo[9:12], exo[12:15])
    x[3:6] = [0.3, -0.2, 0.1]
    x[15:18] = [0.2, -0.1, 0.05]
    expected = loop.dynamics(0.01, x, exo)
    np.testing.assert_allclose(fast_step("indi", settings, case, x, exo, t=0.01), expected,
                               rtol=1e-12, atol=1e-12)


def test_noisy_state_feedback_agrees_between_engines():
    settings = DEFAULT_SETTINGS.with_options(noisy_state_feedback=True)
    case = PAPER_CASES[3]  # bad sensors: a gyro bias
    a = simulate_control("ndi_ndo", case, settings, case_index=3, n_steps=200)
    b = simulate_fast("ndi_ndo", case, settings, case_index=3, n_steps=200)
    assert _rel_err(a["w"], b["w"]) <= RTOL


def test_one_realisation_alone_equals_inside_the_batch():
    case = PAPER_CASES[5]
    batch = [Lane(c, case, 5, r, seed=4) for r in range(3) for c in ("indi", "ndi_ndo")]
    full = run_lanes(batch, DEFAULT_SETTINGS, n_steps=3000)
    alone = run_lanes([Lane("ndi_ndo", case, 5, 2, seed=4)], DEFAULT_SETTINGS, n_steps=3000)
    assert full.metrics[5] == alone.metrics[0]


def test_chunk_size_does_not_change_the_result():
    lanes = [Lane("indi", PAPER_CASES[4], 4, 0), Lane("ndi_ndo", PAPER_CASES[4], 4, 0)]
    a = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=2500, chunk=2500)
    b = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=2500, chunk=333)
    assert a.metrics == b.metrics and a.pair_rms_dw == b.pair_rms_dw


def test_paired_lanes_share_wind_and_noise():
    case = PAPER_CASES[1]
    lanes = [Lane("indi", case, 1, 0, record=True), Lane("ndi_ndo", case, 1, 0, record=True)]
    res = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=50)
    # at k = 0 both loops sit in the same state, so equal measurements mean equal noise
    np.testing.assert_array_equal(res.runs[0]["acc_meas"][0], res.runs[1]["acc_meas"][0])


def test_different_seeds_give_different_noise():
    case = PAPER_CASES[1]
    a = run_lanes([Lane("indi", case, 1, 0, seed=0)], DEFAULT_SETTINGS, n_steps=500)
    b = run_lanes([Lane("indi", case, 1, 0, seed=1)], DEFAULT_SETTINGS, n_steps=500)
    assert a.metrics[0]["rms_R"] != b.metrics[0]["rms_R"]


@pytest.fixture(scope="module")
def diverging_batch():
    # 99 % lighter and less inertial than the model: INDI's incremental gain is 100x too
    # high and the loop blows up within milliseconds; NDI+NDO rides it out.
    unstable = Case("unstable", mass_variation=-0.99, inertia_variation=-0.99)
    lanes = [Lane("indi", unstable, 0, 0, record=True), Lane("ndi_ndo", unstable, 0, 0),
             Lane("indi", PAPER_CASES[0], 1, 0)]
    return run_lanes(lanes, DEFAULT_SETTINGS, n_steps=2000)


def test_diverged_lane_is_marked_with_its_time(diverging_batch):
    t = diverging_batch.diverged_at[0]
    assert t is not None and 0.0 < t < 0.02


def test_diverged_lane_has_nan_metrics(diverging_batch):
    assert all(math.isnan(v) for v in diverging_batch.metrics[0].values())


def test_other_lanes_go_on_after_a_divergence(diverging_batch):
    assert diverging_batch.diverged_at[1] is None and diverging_batch.diverged_at[2] is None


def test_diverged_run_reports_its_status(diverging_batch):
    assert diverging_batch.runs[0].status.startswith("diverged at t=")


def test_pair_with_a_diverged_lane_has_nan_wrench_difference(diverging_batch):
    assert math.isnan(diverging_batch.pair_rms_dw[(0, 1)])


def test_recorded_trajectory_is_decimated():
    res = run_lanes([Lane("indi", PAPER_CASES[0], 0, 0, record=True)], DEFAULT_SETTINGS,
                    n_steps=1000, record_every=10)
    assert res.runs[0]["p"].shape == (100, 3)


def test_unknown_controller_is_rejected():
    with pytest.raises(ValueError, match="unknown controller 'pid'; known: indi, ndi_ndo"):
        run_lanes([Lane("pid", PAPER_CASES[0])], DEFAULT_SETTINGS, n_steps=10)


def test_bad_record_every_is_rejected():
    with pytest.raises(ValueError, match="record_every"):
        run_lanes([Lane("indi", PAPER_CASES[0])], DEFAULT_SETTINGS, n_steps=10, record_every=0)


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("sync", [True, False])
def test_initial_lane_state_is_the_python_control_initial_state(controller, sync):
    from indindo.diagrams.fast import initial_loop_state

    settings = DEFAULT_SETTINGS.with_options(synchronize=sync)
    case = PAPER_CASES[5]
    exo0 = np.concatenate([[3.0, 2.0, 0.5], np.zeros(6), [0.01, -0.02, 0.03], [0.1, 0.2, 0.3],
                           np.zeros(N_EXO - 15)])
    loop = make_loop(controller, settings, case)
    expected = loop_initial_state(loop, settings, case, exo0[0:3], exo0[9:12], exo0[12:15])
    lane_state = initial_loop_state(controller, settings, case, exo0)
    np.testing.assert_array_equal(lane_state, expected)


# ------------------------------------------------ rotor-input metrics in both engines (S16)
@pytest.fixture(scope="module")
def vehicle_metric_pairs():
    """(control engine's recorded-run metrics, fast engine's stepping metrics) by
    (vehicle, case, controller), 0.05 s with a steady-state window from 0.02 s."""
    from dataclasses import replace

    from indindo.diagrams.metrics import rotor_box, vehicle_run_metrics

    out = {}
    for vehicle in ("paper", "realistic"):
        settings = replace(DEFAULT_SETTINGS.with_vehicle(vehicle), steady_state_start=0.02)
        box = rotor_box(settings)
        for index in (0, 4):  # nominal, extreme_wind
            case = PAPER_CASES[index]
            lanes = [Lane(c, case, index) for c in ("indi", "ndi_ndo")]
            fast = run_lanes(lanes, settings, n_steps=N_AGREE)
            for lane, metrics in zip(lanes, fast.metrics):
                run = simulate_control(lane.controller, case, settings, case_index=index,
                                       n_steps=N_AGREE)
                control = vehicle_run_metrics(run["w"], run["u"], box,
                                              sample_time=settings.sample_time,
                                              steady_state_start=settings.steady_state_start)
                out[(vehicle, case.name, lane.controller)] = (control, metrics)
    return out


def test_both_engines_give_the_same_rotor_input_metrics(vehicle_metric_pairs):
    from indindo.diagrams.metrics import VEHICLE_METRICS

    control = np.array([[c[k] for k in VEHICLE_METRICS] for c, _ in vehicle_metric_pairs.values()])
    fast = np.array([[f[k] for k in VEHICLE_METRICS] for c, f in vehicle_metric_pairs.values()])
    same_nan = np.array_equal(np.isnan(control), np.isnan(fast))
    finite = np.isfinite(control)
    assert same_nan and _rel_err(control[finite], fast[finite]) <= RTOL


def test_both_engines_give_the_same_applied_energy_on_the_paper_vehicle(vehicle_metric_pairs):
    # the recorded run's default held wrench F u is the plant's without rotor lag and
    # command delay (on the realistic vehicle the fast engine's own sum is the reference)
    pairs = [(c["energy_applied"], f["energy_applied"])
             for (vehicle, _, _), (c, f) in vehicle_metric_pairs.items() if vehicle == "paper"]
    control, fast = np.array(pairs).T
    assert _rel_err(control, fast) <= RTOL


def test_the_realistic_vehicle_reaches_a_limit_within_the_agreement_runs(vehicle_metric_pairs):
    # the agreement above covers saturated steps, not only free ones
    assert max(fast["frac_at_limit"] for (vehicle, _, _), (_, fast)
               in vehicle_metric_pairs.items() if vehicle == "realistic") > 0.0


def test_pair_rms_dw_with_the_reference_lane_last_and_several_chunks():
    # the reference's group steps each chunk first whatever the lane order
    case = PAPER_CASES[3]
    lanes = [Lane(c, case, 3, 0, record=True) for c in ("ndi_ndo", "ndi", "indi")]
    res = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=800, chunk=300)
    rms = [np.sqrt(np.mean(np.sum((res.runs[2]["w"] - res.runs[i]["w"]) ** 2, axis=1)))
           for i in (0, 1)]
    assert [res.pair_rms_dw[(2, 0)], res.pair_rms_dw[(2, 1)]] == pytest.approx(rms, rel=1e-12)


def test_the_reference_of_a_chunk_is_lissajous_at_each_step():
    from indindo.blocks.reference import lissajous
    from indindo.diagrams.fast import reference_chunk, shared_parameters

    c = shared_parameters(DEFAULT_SETTINGS)
    out = np.zeros((5, 24))
    reference_chunk(7, 5, c, out)
    expected = np.zeros((5, 24))
    for j in range(5):
        lissajous((7 + j) * c.sample_time, *c.reference[:6], expected[j])
    assert np.array_equal(out, expected)


def test_a_small_batch_keeps_the_default_chunk():
    from indindo.diagrams.fast import DEFAULT_CHUNK, chunk_steps

    assert chunk_steps(10, 10, 10**5) == DEFAULT_CHUNK


def test_the_chunk_buffers_of_ten_thousand_lanes_stay_within_the_bound():
    from indindo.diagrams.fast import CHUNK_BYTES, DEFAULT_CHUNK, DRAW_FLOATS, N_EXO, chunk_steps

    # two laws: 5000 realisations, each with a reference lane
    chunk = chunk_steps(5000, 5000, 10**5)
    per_step = 8 * (2 * N_EXO * 5000 + 6 * 5000 + 24 + DRAW_FLOATS)
    assert chunk < DEFAULT_CHUNK and chunk * per_step <= CHUNK_BYTES


def test_a_given_chunk_is_kept_up_to_the_horizon():
    from indindo.diagrams.fast import chunk_steps

    assert (chunk_steps(10**6, 10**6, 500, 100), chunk_steps(1, 1, 50, 100)) == (100, 50)


def test_the_set_up_is_part_of_the_wall_time_and_the_chunk_is_reported():
    from indindo.diagrams.fast import chunk_steps

    lanes = [Lane(c, PAPER_CASES[1], 1, 0) for c in ("indi", "ndi_ndo")]
    res = run_lanes(lanes, DEFAULT_SETTINGS, n_steps=30)
    assert 0 < res.setup_time <= res.wall_time and res.chunk == chunk_steps(1, 1, 30)


def test_source_slices_cover_every_realisation_once_about_two_per_thread():
    from indindo.diagrams.fast.streams import _source_slices

    assert _source_slices(9, 2) == [slice(0, 3), slice(3, 6), slice(6, 9)]


# ------------------------------------------------------------------ the batch set-up
def _first_exogenous(streams):
    exo = np.zeros((len(streams), 1, N_EXO))
    streams.take_into(exo, 1)
    return exo[:, 0]


def test_lanes_of_equal_keys_and_models_share_a_realisation_in_order_of_appearance():
    from dataclasses import replace

    from indindo.diagrams.fast.streams import _realisations

    case = PAPER_CASES[3]
    twin = replace(case, name="twin")  # another case object with the same wind and sensor
    lanes = [Lane("indi", case, 3, 1), Lane("ndi_ndo", twin, 3, 1), Lane("indi", case, 3, 0),
             Lane("indi", PAPER_CASES[0], 3, 1)]
    assert _realisations(lanes, DEFAULT_SETTINGS.sample_time)[1].tolist() == [0, 0, 1, 2]


def test_batch_realisations_draw_each_lanes_own_streams():
    """The realisations built from keys (below 2^32, above it, beyond 64 bits) draw what
    each lane's source draws alone (exact)."""
    from indindo.blocks.exogenous import ExogenousSource
    from indindo.diagrams.fast.streams import _realisations

    Ts = DEFAULT_SETTINGS.sample_time
    for seed in (5, 2**40, 2**70):
        lanes = [Lane("indi", PAPER_CASES[i], i, r, seed) for i in (2, 5) for r in (0, 4)]
        streams, index, _ = _realisations(lanes, Ts)
        exo = _first_exogenous(streams)
        for ln, s in zip(lanes, index):
            alone = ExogenousSource(ln.case.wind, ln.case.sensor, Ts, seed, ln.case_index,
                                    ln.rep).take(1)
            np.testing.assert_array_equal(exo[s][[0, 1, 2, 9, 10, 11, 12, 13, 14]],
                                          np.hstack(alone)[0])


def test_an_integral_float_seed_is_that_integer():
    from indindo.diagrams.fast.streams import _realisations

    Ts = DEFAULT_SETTINGS.sample_time
    as_float = _first_exogenous(_realisations([Lane("indi", PAPER_CASES[1], 1, 2, 3.0)], Ts)[0])
    as_int = _first_exogenous(_realisations([Lane("indi", PAPER_CASES[1], 1, 2, 3)], Ts)[0])
    np.testing.assert_array_equal(as_float, as_int)


def test_a_negative_rep_is_refused_naming_it_before_any_step():
    with pytest.raises(ValueError, match=r"^rep must be a non-negative integer, got -2$"):
        run_lanes([Lane("indi", PAPER_CASES[0], 0, 0), Lane("indi", PAPER_CASES[0], 0, -2)],
                  DEFAULT_SETTINGS, n_steps=2)


def test_batch_initial_states_are_each_lanes_initial_state():
    """Every law on several cases and realisations (the MBO and ESO initialisers lane by
    lane, the others at once): each row is ``initial_loop_state`` of its lane (exact)."""
    from indindo.diagrams.fast.batch import LawGroup, _initial_states
    from indindo.diagrams.fast.state import _layout, initial_loop_state
    from indindo.diagrams.fast.streams import _realisations

    S = DEFAULT_SETTINGS
    lanes = [Lane(c, PAPER_CASES[i], i, r) for i in (0, 3, 5) for r in range(2)
             for c in CONTROLLERS]
    streams, index, _ = _realisations(lanes, S.sample_time)
    exo = _first_exogenous(streams)
    groups = {c: LawGroup(registry.get(c),
                          np.array([i for i, ln in enumerate(lanes) if ln.controller == c]),
                          _layout(registry.get(c), S), (), None) for c in CONTROLLERS}
    n_x = max(g.layout.n_states for g in groups.values())
    x = np.zeros((len(lanes), n_x))
    _initial_states(lanes, S, groups, exo, index, x)
    for i, ln in enumerate(lanes):
        alone = initial_loop_state(ln.controller, S, ln.case, exo[index[i]])
        np.testing.assert_array_equal(x[i, :alone.size], alone)
        assert not x[i, alone.size:].any()


def test_pairs_are_the_reference_and_each_other_law_of_a_realisation():
    """Against a dictionary of realisations (shuffled lanes, a controller twice on one
    realisation: its last lane counts), order included."""
    from indindo.diagrams.fast.streams import _pairs, _realisations

    rng = np.random.default_rng(7)
    lanes = [Lane(str(rng.choice(["indi", "ndi_ndo", "ndi"])), PAPER_CASES[int(rng.integers(2))],
                  int(rng.integers(2)), int(rng.integers(3))) for _ in range(60)]
    by_real: dict = {}
    for i, ln in enumerate(lanes):
        by_real.setdefault((ln.case.name, ln.case_index, ln.rep, ln.seed), {})[ln.controller] = i
    expect = [[d["indi"], i] for d in by_real.values() if "indi" in d
              for c, i in d.items() if c != "indi"]
    key_code = _realisations(lanes, DEFAULT_SETTINGS.sample_time)[2]
    assert _pairs(lanes, "indi", key_code).tolist() == expect


# ------------------------------------------------------------------ matched latency (S16.4)
#: the two laws' wrenches agree to rounding: relative to the largest wrench component
EQUIVALENCE_RTOL = 1e-9
N_LATENCY = 3000  # 0.3 s


def _latency(d, feedback="matched"):
    from indindo.blocks.vehicle import Latency, VehicleOptions

    return DEFAULT_SETTINGS.with_vehicle(
        VehicleOptions(latency=Latency(imu_samples=d, wrench_feedback=feedback)))


def _nominal_lanes(laws):
    nominal = PAPER_CASES[0]
    return [Lane(law, nominal, 0, 0, 0, record=True) for law in laws]


@pytest.fixture(scope="module")
def latency_batches():
    laws = ("indi", "ndi_ndo", "ndi_mbo", "ndi_eso")
    return {(d, fb): run_lanes(_nominal_lanes(laws), _latency(d, fb), n_steps=N_LATENCY)
            for d in (1, 2, 3) for fb in ("matched", "unmatched")}


@pytest.mark.parametrize("d", [1, 2, 3])
def test_matched_imu_latency_keeps_the_nominal_equivalence_in_the_fast_engine(latency_batches,
                                                                             d):
    runs = latency_batches[d, "matched"].runs
    a, b = runs[0]["w"], runs[1]["w"]
    assert np.abs(a - b).max() <= EQUIVALENCE_RTOL * np.abs(a).max()


@pytest.mark.parametrize("d", [1, 2, 3])
def test_the_laws_that_read_the_true_state_ignore_the_wrench_matching(latency_batches, d):
    # ndi_mbo and ndi_eso read the undelayed wrench either way: the same run bit for bit
    matched, unmatched = latency_batches[d, "matched"], latency_batches[d, "unmatched"]
    for lane in (2, 3):
        for name, signal in matched.runs[lane].signals.items():
            np.testing.assert_array_equal(signal, unmatched.runs[lane].signals[name])


def test_the_matched_wrench_delay_is_stepped_in_the_lane_state():
    from indindo.diagrams.fast import vehicle_offsets

    offsets = vehicle_offsets(_latency(2))
    assert list(offsets) == ["imu_acc_delay", "imu_gyro_delay", "wrench_delay"]
    assert "wrench_delay" not in vehicle_offsets(_latency(2, "unmatched"))


@pytest.mark.parametrize("controller, delayed", [("indi", True), ("ndi_ndo", True),
                                                 ("ndi", False), ("ndi_mbo", False),
                                                 ("ndi_eso", False)])
def test_only_the_laws_that_read_the_imu_read_the_delayed_wrench_in_the_fast_engine(
        controller, delayed):
    from indindo.diagrams.fast import shared_parameters

    assert shared_parameters(_latency(2), controller).delayed_wrench is delayed
