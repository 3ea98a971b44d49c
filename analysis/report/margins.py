"""The margins section of the report (``analysis.margins``): loop margins at the plant
input per law and channel, the simulated delay and effectiveness limits beside the linear
ones, and the rotor noise; the table is also ``data/margins.csv``. Every number and
verdict comes from the summary."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings

from ..format import measured, number
from ..margins import CHANNELS, summary
from ..outputs import write_csv, write_markdown
from .context import ReportContext, SectionOutput, section

__all__ = ["CSV_COLUMNS", "TITLE", "TRACKING_FLOOR", "margin_rows", "section_lines",
           "write_margins", "write_section"]

TITLE = "Margins and robustness"
#: [mm, mrad] an added tracking error below this is the rounding of two runs' difference
TRACKING_FLOOR = 1e-6
CSV_COLUMNS = ("law", "channel", "gain_margin", "lower_gain_margin", "phase_margin_deg",
               "crossover_rad_s", "delay_margin_samples", "delay_margin_ms", "disk_margin",
               "peak_sensitivity", "peak_complementary", "actuator_phase_margin_deg",
               "actuator_delay_margin_samples", "actuator_delay_margin_ms",
               "simulated_delay_limit_samples", "linear_delay_limit_samples",
               "simulated_gain_limit")


def _f(x, digits: int = 3) -> str:
    if x is None:
        return "-"
    return number(float(x), digits)


def margin_rows(s: dict) -> list[dict]:
    """One row per law and channel (``CSV_COLUMNS``): the effectiveness loop's margins,
    the actuator loop's phase and delay margins, and the simulated limits (the delay limit
    is the whole loop's, on the row of the channel with the smallest linear margin)."""
    Ts = s["sample_time_s"]
    rows = []
    for law in s["controllers"]:
        eff = s["margins"][law]["effectiveness"]["channels"]
        act = s["margins"][law]["actuator"]["channels"]
        delay = s["delay"][law]["nominal"]
        for ch in CHANNELS:
            e, a = eff[ch], act[ch]
            sim_d = lin_d = None
            if delay.get("linear_channel") == ch:
                lin_d = delay["linear_samples"]
                sim_d = (delay.get("simulated") or {}).get("limit")
            rows.append({
                "law": law, "channel": ch, "gain_margin": e["gain_margin"],
                "lower_gain_margin": e["lower_gain_margin"],
                "phase_margin_deg": e["phase_margin_deg"], "crossover_rad_s": e["crossover_rad_s"],
                "delay_margin_samples": e["delay_margin_samples"],
                "delay_margin_ms": 1e3 * e["delay_margin_s"], "disk_margin": e["disk_margin"],
                "peak_sensitivity": e["peak_sensitivity"],
                "peak_complementary": e["peak_complementary"],
                "actuator_phase_margin_deg": a["phase_margin_deg"],
                "actuator_delay_margin_samples": a["delay_margin_samples"],
                "actuator_delay_margin_ms": 1e3 * a["delay_margin_samples"] * Ts,
                "simulated_delay_limit_samples": sim_d, "linear_delay_limit_samples": lin_d,
                "simulated_gain_limit": (s["gain"][law][ch].get("simulated") or {}).get("limit"),
            })
    return rows


def _label(s: dict, law: str) -> str:
    return s.get("labels", {}).get(law, law)


def _delay_lines(s: dict) -> list[str]:
    Ts = s["sample_time_s"]
    L = ["### Command latency: linear delay margin and simulation\n",
         f"The actuator loop's delay margin for one delay in every channel (characteristic "
         f"loci; the smallest loop-at-a-time margin and its channel in brackets) against "
         f"the first command latency, in whole samples of {_f(1e3 * Ts)} ms, whose "
         f"deterministic run from hover grows ({_f(s['settings']['delay_horizon_s'])} s "
         f"runs from the linear margin's first unstable whole delay and the one before, "
         f"on by one sample where a run disagrees); the windy case holds the mean wind of "
         f"`{s['windy']['model']}` with its drag.\n",
         "| law | case | linear margin [samples] | [ms] | simulated limit [samples] | [ms] | "
         "simulated - linear [samples] |", "|---|---|---|---|---|---|---|"]
    agree = []
    for law in s["controllers"]:
        for case in ("nominal", "windy"):
            d = s["delay"][law][case]
            if "error" in d:
                L.append(f"| {_label(s, law)} | {case} | no equilibrium | | | | |")
                continue
            sim = d.get("simulated") or {}
            diff = d.get("difference_samples")
            if diff is not None:
                agree.append(abs(diff) <= 1.0)
            L.append(f"| {_label(s, law)} | {case} | {_f(d['linear_samples'], 4)} "
                     f"({_f(d.get('channel_samples'), 4)}, {d['linear_channel']}) | "
                     f"{_f(d['linear_ms'])} | "
                     f"{_f(sim.get('limit'))} | {_f(d.get('simulated_ms'))} | {_f(diff)} |")
    L.append("")
    if agree:
        n_ok = sum(agree)
        L.append(f"The simulated limit is within one sample of the linear margin in {n_ok} of "
                 f"{len(agree)} comparisons.\n")
    return L


def _gain_lines(s: dict) -> list[str]:
    lo, hi = s["settings"]["gain_bracket"]
    L = ["### Control effectiveness: linear gain margin and simulation\n",
         "The plant applies K times the commanded wrench in one channel (the laws keep "
         "their nominal effectiveness); the upper gain margin of the effectiveness loop "
         f"against runs at {_f(lo)} and {_f(hi)} times it (bisected to a relative "
         f"{_f(s['settings']['gain_rtol'])} when both ends hold): the simulated limit is "
         "the smallest K run that grows.\n",
         "| law | " + " | ".join(CHANNELS) + " |", "|---" * (len(CHANNELS) + 1) + "|"]
    ratios, bracketed, runs = [], 0, 0
    for law in s["controllers"]:
        cells = []
        for ch in CHANNELS:
            g = s["gain"][law][ch]
            sim = g.get("simulated") or {}
            if g.get("ratio") is not None:
                ratios.append(g["ratio"])
            if sim:
                runs += 1
                bracketed += sim.get("limit") is not None and sim.get("stable_at") is not None
            cells.append(f"{_f(g['linear'])} / {_f(sim.get('limit'))}")
        L.append(f"| {_label(s, law)} (linear / simulated) | " + " | ".join(cells) + " |")
    L.append("")
    if runs:
        L.append(f"The run at {_f(lo)} times the linear gain margin stays bounded and a run "
                 f"at most {_f(hi)} times it grows in {bracketed} of {runs} channels "
                 "simulated" + (f"; simulated over linear limit at most "
                                f"{_f(max(ratios))}" if ratios else "") + ".\n")
    return L


def _noise_lines(s: dict) -> list[str]:
    if not s.get("noise"):
        return []
    tol = s["settings"]["noise_tol"]
    L = ["### Sensor noise at the rotors\n",
         f"IMU noise of `{s['noise_sensor']}` (biases removed) at hover: the std of the rotor "
         f"commands predicted from the closed loop's noise paths (state covariance of the "
         f"linearised loop) against a {_f(s['settings']['noise_duration_s'])} s run; mean "
         f"over the rotors.\n",
         "| law | predicted std [(rad/s)^2] | simulated std [(rad/s)^2] | simulated / "
         "predicted | rate RMS [(rad/s)^2/s] |", "|---|---|---|---|---|"]
    for law in s["controllers"]:
        n = s["noise"][law]
        pred = sum(n["predicted"]["rotor_std"]) / len(n["predicted"]["rotor_std"])
        sim = n["simulated"].get("rotor_std")
        rate = n["simulated"].get("rotor_rate_rms")
        r = [x for x in n["ratio"] if x is not None]
        ok = "" if not r else (" (within tolerance)" if max(abs(x - 1) for x in r) <= tol
                               else " (outside tolerance)")
        L.append(f"| {_label(s, law)} | {_f(pred)} | "
                 f"{_f(sum(sim) / len(sim)) if sim else n['simulated'].get('status')} | "
                 f"{(_f(sum(r) / len(r)) + ok) if r else '- (no IMU in the law)'} | "
                 f"{_f(sum(rate) / len(rate)) if rate else '-'} |")
    L.append("")
    return L


def _allocation_lines(s: dict) -> list[str]:
    errs = s.get("allocation_errors") or {}
    if not errs:
        return []
    first = errs[next(iter(errs))]
    L = ["### Allocation errors: where the linear loop stays stable\n",
         "The plant's rotors differ from the allocation the laws invert: thrust and torque "
         f"coefficients scaled by {_f(min(first['thrust_ratios']))}-"
         f"{_f(max(first['thrust_ratios']))} (a grid of {len(first['thrust_ratios'])} x "
         f"{len(first['torque_ratios'])}), both tilt angles off by "
         f"{_f(min(first['tilt_errors_deg']))} to {_f(max(first['tilt_errors_deg']))} deg; "
         "the spectral radius of the hover loop closed through the true allocation, and the "
         "uniform coefficient ratio where it first exceeds 1.\n",
         "| law | max radius, coefficient grid | max radius, tilt errors | stable on both | "
         "uniform ratio limit |", "|---|---|---|---|---|"]
    for law in s["controllers"]:
        e = errs[law]
        L.append(f"| {_label(s, law)} | {_f(max(max(r) for r in e['coefficient_radius']), 6)} "
                 f"| {_f(max(e['tilt_radius']), 6)} | {'yes' if e['all_stable'] else 'no'} | "
                 f"{_f(e['uniform_ratio_limit']) if e['uniform_ratio_limit'] else 'none below 1e4'}"
                 " |")
    L.append("")
    return L


def _rotor_lag_lines(s: dict) -> list[str]:
    lag = s.get("rotor_lag") or {}
    if not lag:
        return []
    first = lag[next(iter(lag))]
    names = list(first["variants"])
    L = ["### Rotor lag and the laws' rotor-speed feedback\n",
         f"First-order rotors of {_f(1e3 * first['time_constant_s'])} ms between the "
         "allocation and the plant; the laws' applied wrench from a rotor model with the "
         "time constant scaled (modelled), from the last command (commanded)"
         + (" or from the rotor state (measured)" if "measured" in names else
            "; with the true time constant the modelled feedback is the rotor state's "
            "(measured) in these deterministic loops")
         + ". Smallest phase margin [deg] / delay margin [samples] of the effectiveness "
         "loop over the channels; unstable loops marked.\n",
         "| law | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for law in s["controllers"]:
        cells = []
        for n in names:
            v = lag[law]["variants"][n]
            mark = "" if v["stable"] else " (unstable)"
            cells.append(f"{_f(v['min_phase_margin_deg'])} / "
                         f"{_f(v['min_delay_margin_samples'])}{mark}")
        L.append(f"| {_label(s, law)} | " + " | ".join(cells) + " |")
    L.append("")
    return L


def _tracking_lines(s: dict) -> list[str]:
    tr = s.get("tracking") or {}
    if not tr.get("laws"):
        return []
    labels = [e[0] for e in tr["errors"]][1:]
    L = ["### Tracking under allocation errors, simulated\n",
         f"Deterministic {_f(tr['duration_s'])} s runs of the reference with the plant's "
         "rotors off the allocation the laws invert (coefficients scaled, both tilt angles "
         "off). Per law and error: the RMS of what the error adds to the position error "
         "[mm] / to the attitude error [mrad], against the law's run without error; "
         "diverged runs marked.\n",
         "| law | " + " | ".join(labels) + " |", "|---" * (len(labels) + 1) + "|"]
    for law, rows in tr["laws"].items():
        cells = []
        for label in labels:
            r = rows[label]
            if r["status"] != "completed":
                cells.append(r["status"])
            else:
                cells.append(" / ".join(
                    "-" if r.get(k) is None else
                    measured(1e3 * r[k], 3, floor=TRACKING_FLOOR, exact_zero=False)
                    for k in ("extra_rms_position_m", "extra_rms_attitude")))
        L.append(f"| {_label(s, law)} | " + " | ".join(cells) + " |")
    stable = [law for law, rows in tr["laws"].items()
              if all(r["status"] == "completed" for r in rows.values())]
    L += ["", f"Bounded under every error: {len(stable)} of {len(tr['laws'])} laws.\n"]
    return L


def section_lines(s: dict, csv_link: str | None = None) -> list[str]:
    """The section's Markdown lines from ``analysis.margins.summary``."""
    L = [f"## {TITLE}\n",
         "The loop of each law, linearised at hover, broken at the plant input in the six "
         "wrench channels. Effectiveness loop: the plant's wrench alone (the laws keep "
         "reading what they commanded); its gain margin is the effectiveness ratio where the "
         "loop goes unstable. Actuator loop: the plant's wrench and what the laws read of "
         "it, where a command latency acts. Loop-at-a-time margins (the other channels "
         "closed); delay margins in ms and samples; disk margin at skew 0.\n"]
    if csv_link:
        L.append(f"The table: [{Path(csv_link).name}]({csv_link}).\n")
    for law in s["controllers"]:
        eff = s["margins"][law]["effectiveness"]
        act = s["margins"][law]["actuator"]["channels"]
        L += [f"### {_label(s, law)}\n",
              "| channel | GM | lower GM | PM [deg] | delay margin [ms] | [samples] | disk "
              "margin | peak abs(S) | peak abs(T) | actuator PM [deg] | actuator delay "
              "margin [ms] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for ch in CHANNELS:
            e, a = eff["channels"][ch], act[ch]
            L.append(f"| {ch} | {_f(e['gain_margin'])} | {_f(e['lower_gain_margin'])} | "
                     f"{_f(e['phase_margin_deg'])} | {_f(1e3 * e['delay_margin_s'])} | "
                     f"{_f(e['delay_margin_samples'])} | {_f(e['disk_margin'])} | "
                     f"{_f(e['peak_sensitivity'])} | {_f(e['peak_complementary'])} | "
                     f"{_f(a['phase_margin_deg'])} | {_f(1e3 * a['delay_margin_s'])} |")
        m = eff["mimo"]
        L.append("")
        L.append(f"MIMO effectiveness loop: peak sigma_max(S) {_f(m['peak_sensitivity'])}, "
                 f"peak sigma_max(T) {_f(m['peak_complementary'])}, disk margin "
                 f"{_f(m['disk_margin'])} ({m['disk_margin_method']}).\n")
    methods = {s["margins"][law]["effectiveness"]["mimo"]["disk_margin_method"]
               for law in s["controllers"]}
    if "unstructured bound" in methods:
        L.append("python-control's MIMO disk margin (`disk_margins` of a loop with more than "
                 "one channel) needs slycot (its `ab13md`, the structured singular value), "
                 "which is not installed: the MIMO disk margins above are the unstructured "
                 "bound 1 / max sigma_max(S - I/2), a lower bound of the structured one. The "
                 "channels' margins need no slycot.\n")
    L += _allocation_lines(s) + _rotor_lag_lines(s)
    if s.get("simulated"):
        L += _delay_lines(s) + _gain_lines(s) + _noise_lines(s) + _tracking_lines(s)
    return L


def write_section(out_dir: Path | str, settings: Settings = DEFAULT_SETTINGS, *,
                  progress: Callable[[int, int], None] | None = None,
                  s: dict | None = None) -> Path:
    """Compute (unless ``s`` is given) and write ``out_dir/margins.md`` and
    ``out_dir/data/margins.csv``; returns the Markdown's path."""
    out_dir = Path(out_dir)
    s = summary(settings, progress=progress) if s is None else s
    csv = write_csv(out_dir / "data" / "margins.csv", margin_rows(s), CSV_COLUMNS)
    text = "\n".join(section_lines(s, csv.relative_to(out_dir).as_posix())) + "\n"
    return write_markdown(out_dir, "margins", text)


def write_margins(ctx: ReportContext) -> SectionOutput:
    """The report's section (``WRITERS``): the table also as ``data/margins.csv``."""
    s = summary(ctx.settings, controllers=ctx.laws or None,
                progress=ctx.bar("report: margins"))
    csv = write_csv(ctx.data / "margins.csv", margin_rows(s), CSV_COLUMNS)
    return section(section_lines(s, ctx.rel(csv)), [csv])
