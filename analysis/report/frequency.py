"""The frequency analysis' section of the report (``analysis.frequency``): observer vs
filter, the noise paths, every law's estimator. Every number comes from the summary."""

from __future__ import annotations

import math
from pathlib import Path

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings

from ..format import number
from ..frequency import CHANNELS, ESTIMATORS, estimator_labels, summary
from ..outputs import write_markdown

__all__ = ["section_text", "write_section"]


def _fmt(x: float, digits: int = 3) -> str:
    """``format.number`` at the section's three significant digits."""
    return number(x, digits)


def _law_lines(s: dict) -> list[str]:
    """The per-law subsection: every law's estimator, bandwidth, lag and noise gain."""
    if "every_law" not in s:
        return []
    f, e = _fmt, s["every_law"]
    units = {"accelerometer": "N^2/(m/s^2)^2", "gyro": "(N m)^2/(rad/s)^2",
             "velocity": "N^2/(m/s)^2", "rate": "(N m)^2/(rad/s)^2"}
    lines = ["### Every law's estimator", "",
             "External wrench (held over a step, as the plant applies it) to estimate, at "
             "hover with the nominal model; the noise gain is the H2 variance gain, x axis, "
             "from white noise on the signal the estimate reads.", "",
             "| law | estimator | channel | bandwidth [rad/s] | lag at 1 rad/s [deg] "
             "| lag at 2 rad/s [deg] | noise from | noise variance gain |",
             "|---|---|---|---|---|---|---|---|"]
    labels = estimator_labels([k for k, v in e["laws"].items() if v is not None])
    for law, est in e["laws"].items():
        if est is None:
            continue
        for ch in CHANNELS:
            d = e["estimators"][f"{est}_{ch}"]
            lines.append(
                f"| {e['labels'][law]} | {labels[est]} | {ch} | "
                f"{f(d['bandwidth_rad_s'])} | {f(d['phase_lag_at_1_rad_s_deg'])} | "
                f"{f(d['phase_lag_at_2_rad_s_deg'])} | {d['noise_signal']} | "
                f"{f(d['noise_variance_gain_x'])} {units[d['noise_signal']]} |")
    lines.append("")
    bare = [e["labels"][k] for k, v in e["laws"].items() if v is None]
    if bare:
        lines += [f"{', '.join(bare)} has no estimator (d_hat = 0): the outer loop alone "
                  "meets a disturbance, and no sensor noise enters through an estimate.", ""]
    if e["not_modelled"]:
        names = ", ".join(e["labels"][k] for k in e["not_modelled"])
        lines += [f"No linear estimator model here for {names}.", ""]
    sn = s.get("state_noise", {})
    if sn:
        sv, sr = s["state_noise_std"]
        cells = ", ".join(f"{k.split('_')[0].upper()} {k.split('_')[1]} {f(v['predicted'])} "
                          f"against {f(v['sample'])}" for k, v in sn.items())
        lines.append(
            f"The MBO and the ESO read the velocity and the rate (the true ones by default; "
            f"the gyro as rate when the outer loop is fed the measured rate), not the "
            f"accelerometer: their estimates carry no accelerometer noise, but the MBO "
            f"differences the velocity. A run of their kernels on white velocity and rate "
            f"noise (std {f(sv)} m/s and {f(sr)} rad/s) gives the variance gains, "
            f"predicted against sampled: {cells}.")
    lines.append("")
    return lines


def section_text(s: dict) -> str:
    """The Markdown of the frequency section; every number comes from ``s`` (``summary``)."""
    e = s["estimators"]
    f = _fmt
    fc_f, fc_t = s["filter_cutoff_force_hz"], s["filter_cutoff_torque_hz"]
    lam_f, lam_t = s["observer_lambda_force_rad_s"], s["observer_lambda_torque_rad_s"]
    lines = [
        "## Observer vs filter",
        "",
        "Both controllers estimate the lumped disturbance from the same raw residual. The NDO "
        "does it with its first-order observer; INDI does it implicitly: with the measured "
        "acceleration and the applied wrench filtered alike, its law is the NDI law with the "
        "low-pass-filtered residual as estimate. The two estimators are therefore the same "
        "first-order low-pass filter with different poles.",
        "",
        "| estimator | channel | bandwidth [Hz] | bandwidth [rad/s] | lag at 1 rad/s [deg] "
        "| lag at 2 rad/s [deg] | lag at bandwidth [deg] |",
        "|---|---|---|---|---|---|---|",
    ]
    indi, ndo = ESTIMATORS  # the paper's pair
    names = {indi: "INDI (implicit, LPF)", ndo: "NDO (observer)"}
    for est in ESTIMATORS:
        for ch in CHANNELS:
            d = e[f"{est}_{ch}"]
            lines.append(
                f"| {names[est]} | {ch} | {f(d['bandwidth_hz'])} | {f(d['bandwidth_rad_s'])} | "
                f"{f(d['phase_lag_at_1_rad_s_deg'])} | {f(d['phase_lag_at_2_rad_s_deg'])} | "
                f"{f(d['phase_lag_at_bandwidth_deg'])} |")
    lines += [
        "",
        f"The observer gains lambda = {f(lam_f)} and {f(lam_t)} rad/s are rad/s, the filter "
        f"cut-offs {f(fc_f)} and {f(fc_t)} Hz are Hz: INDI's implicit estimator is faster by a "
        f"factor {f(e['bandwidth_factor_force'])} (force) and "
        f"{f(e['bandwidth_factor_torque'])} (torque), i.e. 2 pi up to discretisation. At the "
        f"trajectory frequencies the NDO estimate lags by "
        f"{f(e[f'{ndo}_force']['phase_lag_at_1_rad_s_deg'])} to "
        f"{f(e[f'{ndo}_force']['phase_lag_at_2_rad_s_deg'])} deg (force) where INDI's lags by "
        f"{f(e[f'{indi}_force']['phase_lag_at_1_rad_s_deg'])} to "
        f"{f(e[f'{indi}_force']['phase_lag_at_2_rad_s_deg'])} deg. The gap between the two "
        f"estimates passes {f(e['gap_force']['gain_at_1_rad_s'])} and "
        f"{f(e['gap_force']['gain_at_2_rad_s'])} of the force residual at 1 and 2 rad/s "
        f"(torque: {f(e['gap_torque']['gain_at_1_rad_s'])}, "
        f"{f(e['gap_torque']['gain_at_2_rad_s'])}).",
        "",
        f"The matched preset (lambda = {f(s['matched_lambda_force_rad_s'])} and "
        f"{f(s['matched_lambda_torque_rad_s'])} rad/s) gives the observer the same pole as the "
        f"filter: bandwidth factors {f(s['matched_estimators']['bandwidth_factor_force'])} and "
        f"{f(s['matched_estimators']['bandwidth_factor_torque'])}, and the gap transfer "
        f"vanishes (gain {f(s['matched_estimators']['gap_force']['gain_at_1_rad_s'])} at "
        f"1 rad/s).",
        "",
        "### Noise paths",
        "",
        "Sensor white noise reaches the estimates (and one to one the wrench) through the "
        "estimator, and the gyro noise also through the backward difference, which "
        "amplifies it by the sampling rate. Predicted standard deviation (H2 norm times the noise "
        "standard deviation) against the sample value of a noise-only run of the block "
        "kernels, x axis:",
        "",
        "| sensor | estimate | predicted std | sample std |",
        "|---|---|---|---|",
    ]
    units = {"force": "N", "torque": "N m"}
    for q, d in s["noise"].items():
        if q == "ideal":
            continue
        for est in ESTIMATORS:
            for ch in CHANNELS:
                key = f"{est}_{ch}"
                lines.append(f"| {q} | {names[est]} {ch} [{units[ch]}] | "
                             f"{f(d['predicted_std'][key][0])} | "
                             f"{f(math.sqrt(d['sample'][key][0]))} |")
    hq = s["noise"]["high_quality"]["predicted_std"]
    lines += [
        "",
        f"The slower observer filters the noise harder: with the high-quality IMU the torque "
        f"estimate of INDI has a standard deviation of {f(hq[f'{indi}_torque'][0])} N m "
        f"against {f(hq[f'{ndo}_torque'][0])} N m for the NDO.",
        "",
    ]
    lines += _law_lines(s)
    lines += [
        "**What it means for choosing a controller.** With the paper's gains the NDO is not "
        "a bandwidth-matched twin of INDI: it tracks disturbances several times more slowly "
        "and with more lag at the trajectory frequencies, so a slowly varying disturbance "
        "or model error leaks into the tracking error longer; in exchange its estimate, "
        "and hence its wrench, is much less noisy. Matching lambda to 2 pi f_c removes "
        "the difference in the linear model; what then remains between the two designs is "
        "the nonlinear terms and the model mismatch (see the linear section).",
        "",
    ]
    return "\n".join(lines)


def write_section(out_dir: Path, s: dict | None = None, *,
                  settings: Settings = DEFAULT_SETTINGS) -> Path:
    """Write ``out_dir/frequency.md`` (computing the summary unless given); return its path."""
    s = summary(settings) if s is None else s
    return write_markdown(out_dir, "frequency", section_text(s))
