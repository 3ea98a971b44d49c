"""A law registered with its analysis fields appears in every analysis and study.

The toy law is NDI with a first-order observer: the momentum observer's chain, law step
and packing (``ndi_mbo``), registered under its own key with its own ``Estimator`` (the
first-order momentum model of ``diagrams.estimators``, under a new estimator key), an
observer bandwidth and INDI in its shadow. Nothing else is edited: the frequency analysis'
estimators and noise signals, the trade-off study's observer laws and its noise-induced
variance, the shadow pairs, the linear analysis' laws, the report's frequency section and
``indindo controllers`` list it, and unregistering it leaves them as they were. (The
symbolic analysis derives the gap of the paper's pair only: no law list drives it.)
"""

from contextlib import contextmanager
from dataclasses import replace

import pytest

from indindo.analysis import frequency as fq
from indindo.analysis import linear
from indindo.analysis.commands.controllers import lines as controller_lines
from indindo.analysis.report.frequency import section_text
from indindo.analysis.studies import designs, reductions
from indindo.blocks.parameters import DEFAULT_SETTINGS, PAPER_CASES, SENSOR_QUALITIES
from indindo.diagrams import controllers, estimators, registry
from indindo.diagrams.shadow import make_shadow_loop

S = DEFAULT_SETTINGS
TOY_ESTIMATOR = registry.Estimator(
    "toy_first_order", "toy first-order observer", ("velocity", "rate"),
    estimators.ndo_disturbance, estimators.mbo_noise)
TOY = replace(controllers.NDI_MBO, key="toy_first_order_ndi", label="NDI+toy observer",
              colour="tab:olive", estimator=TOY_ESTIMATOR, observer_bandwidth=True,
              shadow="indi", description="NDI with a first-order observer (test law)")
BUILTIN = registry.keys()


@contextmanager
def toy_registered():
    registry.register(TOY)
    try:
        yield TOY.key
    finally:
        registry.unregister(TOY.key)


@pytest.fixture(scope="class")
def toy():
    with toy_registered() as key:
        yield key


@pytest.fixture(scope="class")
def law_summary(toy):
    return fq.law_summary(S)


class TestToyLaw:
    """While the toy is registered (one registration for the class)."""

    # ------------------------------------------------------------ frequency analysis
    def test_toy_has_its_estimator_in_the_frequency_analysis(self, toy):
        assert fq.law_estimators()[toy] == TOY_ESTIMATOR.key

    def test_toy_noise_signals_are_its_estimators(self, toy):
        assert fq.noise_signals()[TOY_ESTIMATOR.key] == ("velocity", "rate")

    def test_toy_disturbance_paths_are_listed(self, toy):
        tfs = fq.disturbance_tfs(S)
        assert {f"{TOY_ESTIMATOR.key}_{ch}" for ch in fq.CHANNELS} <= set(tfs)

    def test_toy_noise_paths_are_listed(self, toy):
        assert {f"{TOY_ESTIMATOR.key}_{ch}" for ch in fq.CHANNELS} <= set(fq.noise_paths(S))

    def test_toy_law_summary_maps_it_to_its_estimator(self, law_summary, toy):
        assert law_summary["laws"][toy] == TOY_ESTIMATOR.key

    @pytest.mark.parametrize("channel", fq.CHANNELS)
    def test_toy_estimator_is_the_momentum_observers_model(self, law_summary, channel):
        # the same model (first-order, momentum) gives the same numbers, bit for bit
        toy_row = law_summary["estimators"][f"{TOY_ESTIMATOR.key}_{channel}"]
        assert toy_row == law_summary["estimators"][f"mbo_{channel}"]

    def test_report_frequency_section_lists_the_toy(self, toy):
        text = section_text(fq.summary(S, n_noise_steps=20_000))
        assert f"| {TOY.label} | {TOY_ESTIMATOR.label} | force |" in text

    # ------------------------------------------------------------ studies
    def test_toy_is_an_observer_law_of_the_tradeoff_study(self, toy):
        size = designs.TradeoffSize(bandwidth_factors=(1.0,), cutoff_scales=(1.0,))
        assert size.laws == ("ndi_ndo", "ndi_mbo", "ndi_eso", toy)

    def test_tradeoff_report_preset_runs_the_toy(self, toy):
        assert toy in designs.preset("tradeoff", "report").laws

    def test_tradeoff_sweep_file_names_the_toy(self, toy):
        text = designs.tradeoff_sweep_text(designs.preset("tradeoff", "report"), 1.0)
        assert f'"{toy}"' in text.split("controllers = ")[1].splitlines()[0]

    @pytest.mark.parametrize("quality", sorted(SENSOR_QUALITIES))
    def test_toy_noise_induced_variance_is_the_momentum_observers(self, toy, quality):
        sensor = SENSOR_QUALITIES[quality]
        st = S.with_options(noisy_state_feedback=True)
        assert (reductions.noise_induced_variance(st, toy, sensor)
                == reductions.noise_induced_variance(st, "ndi_mbo", sensor))

    def test_toy_noise_gains_are_read_from_its_paths(self, toy):
        h2 = reductions.noise_h2(S)
        assert reductions.noise_gains(toy, h2) == reductions.noise_gains("ndi_mbo", h2)

    # ------------------------------------------------------------ shadow, linear, listing
    def test_toy_has_indi_in_its_shadow(self, toy):
        assert registry.shadow_pairs()[toy] == "indi"

    def test_toy_shadow_loop_publishes_the_shadow_wrench(self, toy):
        loop = make_shadow_loop(toy, S, PAPER_CASES[0])
        assert [f"shadow_w[{i}]" for i in range(6)] == [
            n for n in loop.output_labels if n.startswith("shadow_w[")]

    def test_toy_is_a_law_of_the_linear_analysis(self, toy):
        assert linear.linear_laws()[-1] == toy

    def test_toy_is_listed_by_the_controllers_command(self, toy):
        assert controller_lines()[-1].startswith(f"{toy}  {TOY.label}")


# ------------------------------------------------------------------ unregistering
def test_unregistered_toy_leaves_every_list_as_it_was():
    with toy_registered():
        pass
    lists = (registry.keys(), tuple(fq.law_estimators()), registry.observer_laws(),
             tuple(registry.shadow_pairs()), tuple(linear.linear_laws()),
             designs.preset("tradeoff", "report").laws)
    assert lists == (BUILTIN, ("indi", "ndi_ndo", "ndi_mbo", "ndi_eso"),
                     ("ndi_ndo", "ndi_mbo", "ndi_eso"), ("indi", "ndi_ndo"),
                     ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso"),
                     ("ndi_ndo", "ndi_mbo", "ndi_eso"))


# ------------------------------------------------------------------ the fields' checks
def test_estimator_noise_signal_must_be_read():
    with pytest.raises(ValueError, match="reads of 'bad' must include one of"):
        replace(TOY, key="bad", reads=("applied wrench",))


def test_estimator_noise_signals_must_be_known():
    with pytest.raises(ValueError, match="noise_signals of estimator 'bad' must be 2 of"):
        registry.Estimator("bad", "bad", ("lidar", "rate"), estimators.ndo_disturbance,
                           estimators.mbo_noise)


def test_estimator_models_come_in_pairs():
    with pytest.raises(ValueError, match="disturbance and noise of estimator 'bad' must both"):
        registry.Estimator("bad", "bad", ("velocity", "rate"), estimators.ndo_disturbance)


def test_shadow_must_be_another_law():
    with pytest.raises(ValueError, match="shadow of 'bad' must be another law's key"):
        replace(TOY, key="bad", shadow="bad")


def test_estimator_key_names_one_model():
    other = replace(TOY, key="toy_other", estimator=replace(TOY_ESTIMATOR, label="other"))
    with toy_registered():
        registry.register(other)
        try:
            with pytest.raises(ValueError, match="estimator key 'toy_first_order' of "
                                                 "'toy_other' names another estimator"):
                fq.estimator_models()
        finally:
            registry.unregister(other.key)
