"""The reference registry, the packed path both engines read, and the start options."""

from dataclasses import replace

import numpy as np
import pytest

from indindo.blocks import paths, references
from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES, Lissajous
from indindo.blocks.reference import lissajous, reference_arrays

N_AGREE = 300   # 0.03 s per run
RTOL = 1e-9     # relative agreement at every step (tests/test_fast.py's)
#: one instance of every registered path (a short figure-8 and steps, so 0.03 s moves)
PATHS = {
    "lissajous": Lissajous(),
    "lissajous_scaled": paths.ScaledLissajous(speed_factor=0.5),
    "hover": paths.Hover(position=(0.2, -0.1, 0.9)),
    "min_jerk_steps": paths.MinJerkSteps(dwell_time=0.005, move_time=0.05),
    "figure8": paths.FigureEight(peak_speed=1.5),
}
TIMES = np.linspace(-0.5, 7.0, 301)


def _rel_err(a, b):
    scale = np.maximum(np.abs(a), np.abs(b))
    return np.max(np.abs(a - b) / np.where(scale > 1e-12, scale, 1.0))


def _sample(key, times):
    """The registered kernel of ``key`` at each of ``times``: (n, 24)."""
    entry = references.get(key)
    p, out = entry.pack(PATHS[key]), np.empty((len(times), 24))
    for i, t in enumerate(times):
        entry.kernel(float(t), p, out[i])
    return out


def _settings(key, **changes):
    return replace(DEFAULT_SETTINGS, reference=PATHS[key], **changes)


# ------------------------------------------------------------------------ registry
def test_every_registered_path_has_an_instance_here():
    assert tuple(PATHS) == references.keys()


def test_the_default_reference_is_the_papers_lissajous():
    assert references.entry_of(DEFAULT_SETTINGS.reference).key == references.DEFAULT_REFERENCE


@pytest.mark.parametrize("key", list(PATHS))
def test_a_paths_entry_is_found_from_its_instance(key):
    assert references.entry_of(PATHS[key]).key == key


def test_an_unknown_key_is_a_one_line_error_naming_it():
    with pytest.raises(ValueError, match=r"^reference path must be one of .*'spiral'$"):
        references.get("spiral")


def test_a_taken_key_cannot_be_registered_again():
    with pytest.raises(ValueError, match="already registered"):
        references.register("hover", "again", paths.Hover, paths.hover)


# ------------------------------------------------------------------------ settings
@pytest.mark.parametrize("key", list(PATHS))
def test_settings_accept_every_registered_path(key):
    assert _settings(key).reference == PATHS[key]


@pytest.mark.parametrize("bad", ["figure8", 3.0, (1.0, 2.0), None])
def test_a_bad_reference_is_a_one_line_error_naming_reference(bad):
    with pytest.raises(ValueError, match=r"^Settings\.reference must be .*, got ") as err:
        replace(DEFAULT_SETTINGS, reference=bad)
    assert "\n" not in str(err.value) and repr(bad) in str(err.value)


@pytest.mark.parametrize("bad", ["on-path", "", 1])
def test_a_bad_start_is_a_one_line_error_naming_start(bad):
    with pytest.raises(ValueError, match=r"^Settings\.start must be one of .*, got "):
        replace(DEFAULT_SETTINGS, start=bad)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), "2"])
def test_a_bad_ramp_time_is_a_one_line_error_naming_ramp_time(bad):
    with pytest.raises(ValueError, match=r"^Settings\.ramp_time must be "):
        replace(DEFAULT_SETTINGS, ramp_time=bad)


# ------------------------------------------------------------------ the packed path
def test_the_papers_packed_path_starts_with_its_six_numbers():
    packed = references.pack_reference(DEFAULT_SETTINGS)
    assert tuple(packed[:6]) == reference_arrays(DEFAULT_SETTINGS.reference)


def test_the_papers_packed_path_is_the_lissajous_kernel_bit_for_bit():
    packed = references.pack_reference(DEFAULT_SETTINGS)
    expected = np.empty(24)
    for t in TIMES:
        lissajous(float(t), *reference_arrays(DEFAULT_SETTINGS.reference), expected)
        assert np.array_equal(references.evaluate_packed(float(t), packed), expected)


@pytest.mark.parametrize("key", [k for k in PATHS if k != "lissajous"])
def test_a_packed_path_is_its_kernel_bit_for_bit(key):
    packed = references.pack_reference(_settings(key))
    got = np.array([references.evaluate_packed(float(t), packed) for t in TIMES])
    assert np.array_equal(got, paths.sample_path(PATHS[key], TIMES))


@pytest.mark.parametrize("key", list(PATHS))
def test_a_packed_ramp_in_is_paths_ramp_in_bit_for_bit(key):
    settings = _settings(key, start="ramp_in", ramp_time=1.5)
    packed = references.pack_reference(settings)
    expected = np.empty((TIMES.size, 24))
    ramp = references.ramp_of(settings).pack()
    kernel, p = references.get(key).kernel, references.get(key).pack(PATHS[key])
    for i, t in enumerate(TIMES):
        kernel(float(t), p, expected[i])
        paths.ramp_in(float(t), ramp, expected[i], expected[i])
    got = np.array([references.evaluate_packed(float(t), packed) for t in TIMES])
    assert np.array_equal(got, expected)


def test_a_chunk_is_the_packed_path_at_each_step():
    settings = _settings("figure8", start="ramp_in")
    packed = references.pack_reference(settings)
    out = np.empty((7, 24))
    references.fill_reference(11, 7, settings.sample_time, packed, out)
    expected = [references.evaluate_packed((11 + j) * settings.sample_time, packed)
                for j in range(7)]
    assert np.array_equal(out, np.array(expected))


# --------------------------------------------------------------------- ramp-in
@pytest.fixture(params=list(PATHS))
def ramped(request):
    settings = _settings(request.param, start="ramp_in", ramp_time=1.5)
    return settings, references.pack_reference(settings), request.param


def test_the_ramp_in_is_the_path_from_the_ramp_time_on(ramped):
    settings, packed, key = ramped
    after = np.linspace(settings.ramp_time, settings.ramp_time + 5.0, 101)
    got = np.array([references.evaluate_packed(float(t), packed) for t in after])
    assert np.array_equal(got, _sample(key, after))


def test_the_ramp_in_starts_at_the_papers_start_at_rest(ramped):
    settings, packed, _ = ramped
    for t in (-1.0, 0.0):
        out = references.evaluate_packed(t, packed)
        assert np.array_equal(out[0:3], np.asarray(settings.initial_position))
        assert np.array_equal(out[3:9], np.zeros(6))


@pytest.mark.parametrize("edge", ["start", "end"])
def test_the_ramp_in_is_c2_continuous_at_its_ends(ramped, edge):
    """|p, v, a| jump across t = 0 and t = T_r by less than 1e-6 (times 1e-9 s apart:
    the jerk of the blend is bounded, so the change is of order 1e-9)."""
    settings, packed, _ = ramped
    t = 0.0 if edge == "start" else settings.ramp_time
    before = references.evaluate_packed(t - 1e-9, packed)[0:9]
    after = references.evaluate_packed(t + 1e-9, packed)[0:9]
    assert np.max(np.abs(after - before)) < 1e-6


# ------------------------------------------------------------------------ start
@pytest.mark.parametrize("key", list(PATHS))
def test_the_on_path_start_is_the_reference_at_time_zero(key):
    settings = _settings(key, start="on_path")
    p0, v0 = references.initial_motion(settings)
    ref0 = _sample(key, [0.0])[0]
    assert np.array_equal(p0, ref0[0:3]) and np.array_equal(v0, ref0[3:6])


def test_the_papers_start_is_the_initial_position_at_rest():
    p0, v0 = references.initial_motion(DEFAULT_SETTINGS)
    assert np.array_equal(p0, DEFAULT_SETTINGS.initial_position) and not v0.any()


# ---------------------------------------------------------------- both engines
@pytest.fixture(scope="module", params=[(k, s) for k in PATHS
                                        for s in ("paper", "on_path", "ramp_in")],
                ids=[f"{k}-{s}" for k in PATHS for s in ("paper", "on_path", "ramp_in")])
def engine_pair(request):
    from indindo.diagrams.fast import simulate_fast
    from indindo.diagrams.simulate import simulate_control

    key, start = request.param
    settings = _settings(key, start=start, ramp_time=0.02)
    case = PAPER_CASES[1]   # wind, mass mismatch, IMU bias and noise
    controller = ("indi", "ndi_ndo")[list(PATHS).index(key) % 2]   # both laws, in turn
    return (key, start,
            simulate_control(controller, case, settings, case_index=1, n_steps=N_AGREE),
            simulate_fast(controller, case, settings, case_index=1, n_steps=N_AGREE))


def test_both_engines_agree_on_every_path_and_start(engine_pair):
    _, _, control_run, fast_run = engine_pair
    assert max(_rel_err(control_run[k], fast_run[k]) for k in control_run.signals) <= RTOL


def test_an_on_path_start_has_no_initial_tracking_error(engine_pair):
    key, start, control_run, fast_run = engine_pair
    if start != "on_path":
        pytest.skip("the paper's start and the ramp-in start off the path")
    ref0 = references.evaluate_packed(0.0, references.pack_reference(
        _settings(key, start=start)))
    for run in (control_run, fast_run):
        assert not run["e_p"][0].any()
        assert np.array_equal(run["v"][0], ref0[3:6])


def test_a_ramp_in_start_has_no_initial_tracking_error(engine_pair):
    _, start, control_run, fast_run = engine_pair
    if start != "ramp_in":
        pytest.skip("only the ramp-in starts on its own reference")
    for run in (control_run, fast_run):
        assert not run["e_p"][0].any() and not run["v"][0].any()


# ------------------------------------------------------------- hover and wrench steps
def test_the_wrench_profile_is_the_sum_of_the_steps_so_far():
    steps = paths.WrenchSteps(((0.001, (1.0, 0, 0, 0, 0, 0)), (0.002, (0, 0, 0, 0, 0, 0.5))))
    d = references.wrench_profile(steps, 30, 1e-4)
    k = np.arange(30)
    assert np.array_equal(d[:, 0], np.where(k * 1e-4 >= 0.001, 1.0, 0.0))
    assert np.array_equal(d[:, 5], np.where(k * 1e-4 >= 0.002, 0.5, 0.0))


def test_the_fast_engine_flies_a_hover_against_the_wrench_steps():
    """Identical up to the first step's sample, different after it."""
    from indindo.diagrams.fast import simulate_fast

    settings = _settings("hover", start="on_path")
    steps = paths.WrenchSteps(((0.005, (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)),))
    d_ext = references.wrench_profile(steps, 200, settings.sample_time)
    calm = simulate_fast("indi", PAPER_CASES[0], settings, n_steps=200)
    pushed = simulate_fast("indi", PAPER_CASES[0], settings, n_steps=200, d_ext=d_ext)
    first = int(np.flatnonzero(d_ext[:, 0])[0])
    assert np.array_equal(calm["p"][:first + 1], pushed["p"][:first + 1])
    assert not np.array_equal(calm["p"][first + 2:], pushed["p"][first + 2:])


@pytest.mark.parametrize("controller", ["indi", "ndi_ndo", "ndi_mbo"])
def test_both_engines_agree_on_a_hover_against_wrench_steps(controller):
    from indindo.diagrams.fast import simulate_fast
    from indindo.diagrams.simulate import simulate_control

    settings = _settings("hover", start="on_path")
    steps = paths.WrenchSteps(((0.0, (0.5, 0.0, 0.0, 0.0, 0.0, 0.0)),
                               (0.005, (0.0, -1.0, 0.0, 0.0, 0.0, 0.02))))
    d_ext = references.wrench_profile(steps, N_AGREE, settings.sample_time)
    control_run = simulate_control(controller, PAPER_CASES[1], settings, case_index=1,
                                   n_steps=N_AGREE, d_ext=d_ext)
    fast_run = simulate_fast(controller, PAPER_CASES[1], settings, case_index=1,
                             n_steps=N_AGREE, d_ext=d_ext)
    assert max(_rel_err(control_run[k], fast_run[k]) for k in control_run.signals) <= RTOL


def test_a_wrench_profile_of_the_wrong_shape_is_refused_by_python_control():
    from indindo.diagrams.simulate import simulate_control

    with pytest.raises(ValueError, match=r"d_ext must have shape \(10, 6\), got \(9, 6\)"):
        simulate_control("indi", PAPER_CASES[0], DEFAULT_SETTINGS, n_steps=10,
                         d_ext=np.zeros((9, 6)))
