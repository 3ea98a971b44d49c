"""The report's findings: rules over the computed results that answer the paper's question.

Each rule reads the numbers the report already computed (the base campaign's summary, the
claims' verdicts, the ablations, the verdict study's points, the feasibility and laws
tables) and returns a :class:`Finding`: one or two sentences with their numbers, the
evidence they rest on (which run, ablation or study point, and the report section that
shows its table) and what would change it (the points of the verdict study and the
ablations at which the claim behind it takes another verdict). Nothing in a finding is
fixed text that does not depend on the data: a rule that lacks its data says so, and when
the data change, the sentences change. ``compute_findings`` runs every rule of ``RULES``
on one :class:`FindingInputs`; a test feeds altered inputs (a gap that vanishes, a case
that diverges) and reads the sentences that follow.

Conventions. A ratio ``a / b`` is printed ``x1.23``; a difference is printed in the
metric's unit; a relative quantity is never taken against a value at the zero floor
(rounding level). The orientation error ``e_R`` (MODEL.md S7) is ``sin`` of the tilt for
a single-axis error, so an RMS_R is shown in degrees as ``asin(RMS_R)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from indindo.blocks.parameters import Case, Settings
from indindo.diagrams.controllers import PAPER_CONTROLLERS

from .claim_checks import GAIN_CASES, inversion_gain
from .claims import (DEFAULT_THRESHOLDS, EQUIVALENCE_RELATIVE_TOLERANCE, EQUIVALENCE_TOLERANCE,
                     MISMATCH_CASES, NOT_EVALUATED, ClaimResult, ClaimThresholds)
from .format import measured, measured_relative, number, scientific

__all__ = ["FINDING_KEYS", "MECHANISM", "RULES", "Evidence", "Finding", "FindingInputs",
           "StudyPoints",
           "accelerometer_bias_error", "bad_sensor_finding", "compute_findings",
           "degrees", "feasibility_finding", "laws_finding", "linear_orientation_ratio",
           "mismatch_finding", "nominal_finding", "orientation_finding", "ratio_text"]

INDI, NDO = PAPER_CONTROLLERS
#: the S12 metrics a finding reads, with the names and units the report prints
METRICS = {"rms_p": ("RMS_p", "m"), "rms_R": ("RMS_R", ""), "rms_p_ss": ("RMS_p_ss", "m"),
           "rms_R_ss": ("RMS_R_ss", ""), "energy": ("E_w", "N^2 s")}
#: the signal a law reads that makes it blind to IMU errors in the translational channel
TRUE_STATE = "true velocity or rate"
ACCELEROMETER = "accelerometer"


# ------------------------------------------------------------------ data
@dataclass(frozen=True)
class Evidence:
    """What a finding rests on: ``what`` (the run, ablation or study point) and ``section``
    (the key of the report section whose table shows it: ``summary``, ``claims``,
    ``ablations``, ``vehicle``, ``laws``, ``study_verdicts``, ``study_mismatch``,
    ``study_tradeoff``)."""

    what: str
    section: str


@dataclass(frozen=True)
class Finding:
    """One finding: ``text`` (one or two sentences with numbers), the evidence, what would
    change it, and the numbers behind it by name (for tests and tables)."""

    key: str
    title: str
    text: str
    evidence: tuple[Evidence, ...]
    changes: str
    values: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class StudyPoints:
    """The verdict study as the findings read it.

    ``labels``: one per point (``base`` first, then ``factor=value``); ``verdicts[label]``:
    claim key -> verdict; ``means[label]``: ``(case, controller, metric)`` -> mean over the
    realisations; ``reps``: realisations per stochastic case.
    """

    labels: tuple[str, ...]
    verdicts: Mapping[str, Mapping[str, str]]
    means: Mapping[str, Mapping[tuple[str, str, str], float]]
    reps: int = 0


@dataclass(frozen=True)
class FindingInputs:
    """Everything the rules read (built by ``analysis.report.findings`` from the report's
    context).

    Attributes
    ----------
    summary : the base campaign's summary rows (every law run).
    claims : the claims' verdicts on the base campaign.
    settings : the base settings.
    cases : the cases run.
    variants : the ablations' summary rows by variant key.
    variant_labels : each variant's label.
    variant_claims : the claims' verdicts per ablation.
    laws : the laws compared: key -> (label, signals read).
    vehicle : ``report.vehicle.vehicle_summary`` (None: not computed).
    study : the verdict study (None: not run).
    mismatch : per metric, the largest |INDI - NDI+NDO| relative difference over the mass x
        inertia map and the number of points (empty: not run).
    tradeoff : the trade-off study's rows (``studies.reductions.TradeoffTables.rows``;
        empty: not run).
    thresholds : the claims' thresholds (the practical threshold reads "matters").
    """

    summary: Sequence[dict]
    claims: Sequence[ClaimResult]
    settings: Settings
    cases: Sequence[Case]
    variants: Mapping[str, Sequence[dict]] = field(default_factory=dict)
    variant_labels: Mapping[str, str] = field(default_factory=dict)
    variant_claims: Mapping[str, Sequence[ClaimResult]] = field(default_factory=dict)
    laws: Mapping[str, tuple[str, tuple[str, ...]]] = field(default_factory=dict)
    vehicle: Mapping | None = None
    study: StudyPoints | None = None
    mismatch: Mapping[str, tuple[float, int]] = field(default_factory=dict)
    tradeoff: Sequence[dict] = ()
    thresholds: ClaimThresholds = DEFAULT_THRESHOLDS

    def row(self, case: str, controller: str, rows: Sequence[dict] | None = None
            ) -> dict | None:
        """The summary row of (case, controller) (of ``rows``, default the base's)."""
        for r in self.summary if rows is None else rows:
            if r["case"] == case and r["controller"] == controller:
                return r
        return None

    def mean(self, case: str, controller: str, metric: str,
             rows: Sequence[dict] | None = None) -> float:
        """The mean of ``metric`` (NaN when the row or the value is missing or every run of
        the row diverged)."""
        r = self.row(case, controller, rows)
        if r is None or int(r.get("n_reps", 1)) <= int(r.get("n_diverged", 0)):
            return math.nan
        return float(r.get(metric, math.nan))

    def case(self, name: str) -> Case | None:
        return next((c for c in self.cases if c.name == name), None)

    def label(self, controller: str) -> str:
        return self.laws.get(controller, (controller, ()))[0] if controller in self.laws \
            else {INDI: "INDI", NDO: "NDI+NDO"}.get(controller, controller)


# ------------------------------------------------------------------ helpers
def ratio_text(x: float) -> str:
    """A ratio as the findings print it: ``x1.23`` (``n/a`` when not finite)."""
    return f"x{number(x, 3)}" if math.isfinite(x) else "n/a"


def degrees(rms_R: float) -> float:
    """An RMS of ``e_R`` as the tilt [deg] of a single-axis error: ``asin(min(x, 1))``."""
    return math.degrees(math.asin(min(max(rms_R, 0.0), 1.0))) if math.isfinite(rms_R) \
        else math.nan


def _ratio(a: float, b: float, floor: float) -> float:
    """``a / b``; NaN when ``b`` is at the zero floor (no ratio of rounding noise)."""
    if not (math.isfinite(a) and math.isfinite(b)) or abs(b) <= floor:
        return math.nan
    return a / b


def _signed_pct(x: float) -> str:
    return ("+" if x > 0 else "") + f"{number(100 * x, 3)} %"


def _join(items: Sequence[str]) -> str:
    items = list(items)
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _claim(inputs: FindingInputs, key: str) -> ClaimResult | None:
    return next((c for c in inputs.claims if c.key == key), None)


def _changes(inputs: FindingInputs, keys: Sequence[str]) -> str:
    """Where the claims ``keys`` take another verdict than at the base: the ablations and
    the verdict study's points, by name; the sentence says when neither ran."""
    parts = []
    for key in keys:
        base = _claim(inputs, key)
        if base is None:
            continue
        where = [f"ablation `{k}` ({v.verdict})" for k, res in inputs.variant_claims.items()
                 for v in res if v.key == key and v.verdict != base.verdict]
        if inputs.study is not None:
            st = inputs.study
            b = st.verdicts.get("base", {}).get(key)
            where += [f"{lab} ({st.verdicts[lab][key]})" for lab in st.labels[1:]
                      if key in st.verdicts.get(lab, {}) and st.verdicts[lab][key] != b]
        ran = bool(inputs.variant_claims) or inputs.study is not None
        if not ran:
            parts.append(f"`{key}`: no ablation or verdict study ran, so nothing says what "
                         "would change it")
        elif where:
            parts.append(f"`{key}` ({base.verdict} here) changes at {_join(where)}")
        else:
            parts.append(f"`{key}` ({base.verdict}) keeps its verdict at every ablation "
                         "and study point")
    return "; ".join(parts) + "." if parts else "No claim backs this finding."


def _missing(key: str, title: str, why: str) -> Finding:
    return Finding(key, title, f"Not evaluated: {why}.", (), "Nothing computed.", {})


# ------------------------------------------------------------------ rule 1
def nominal_finding(inputs: FindingInputs) -> Finding:
    """Nominal equivalence: to what precision, and which modelling choices break it."""
    key, title = "nominal_equivalence", "Nominal equivalence"
    dw = inputs.mean("nominal", INDI, "rms_dw")
    if not math.isfinite(dw):
        return _missing(key, title, "no completed nominal run of INDI")
    claim = _claim(inputs, "nominal_equivalence")
    rel = claim.values.get("nominal.max_rel_diff", math.nan) if claim else math.nan
    tol = inputs.thresholds.equivalence_tolerance
    values = {"nominal.rms_dw": dw, "nominal.max_rel_diff": rel}
    if dw <= tol:
        head = (f"Without mismatch, wind or noise INDI and NDI+NDO command the same wrench to "
                f"rounding: RMS_dw {measured(dw, 2)} (tolerance {scientific(tol, 0)})"
                + (f", and their RMS_p, RMS_p_ss and E_w agree to a relative "
                   f"{measured_relative(rel)}" if math.isfinite(rel) else "") + ".")
    else:
        head = (f"In the nominal case INDI and NDI+NDO do not command the same wrench: "
                f"RMS_dw = {number(dw)}, above the rounding tolerance {scientific(tol, 0)}.")
    breaks, keeps = [], []
    evidence = [Evidence("base campaign, nominal case", "summary")]
    for k, rows in inputs.variants.items():
        v = inputs.mean("nominal", INDI, "rms_dw", rows)
        if not math.isfinite(v):
            continue
        values[f"{k}.nominal.rms_dw"] = v
        (breaks if v > tol else keeps).append(f"`{k}` (RMS_dw {measured(v, 3)})")
    if inputs.variants:
        evidence.append(Evidence("ablations " + ", ".join(f"`{k}`" for k in inputs.variants)
                                 + ", nominal case", "ablations"))
    if inputs.study is not None:
        for lab in inputs.study.labels[1:]:
            v = inputs.study.means.get(lab, {}).get(("nominal", INDI, "rms_dw"), math.nan)
            if math.isfinite(v):
                values[f"{lab}.nominal.rms_dw"] = v
                if v > tol:
                    breaks.append(f"{lab} (RMS_dw {measured(v, 3)})")
        evidence.append(Evidence("verdict study, nominal case at every point",
                                 "study_verdicts"))
    tail = (f" Modelling choices that break it: {_join(breaks)}; it survives "
            f"{_join(keeps) if keeps else 'no ablation'}."
            if breaks else (" No ablation or study point breaks it." if len(evidence) > 1
                            else " No ablation or study point ran to test what breaks it."))
    return Finding(key, title, head + tail, tuple(evidence),
                   _changes(inputs, ["nominal_equivalence"]), values)


# ------------------------------------------------------------------ rule 2
def linear_orientation_ratio(settings: Settings) -> float:
    """The linear prediction of RMS_R(NDI+NDO) / RMS_R(INDI) for a slow torque disturbance.

    Both laws estimate the disturbance through a first-order lag: the NDO with its torque
    bandwidth lambda_tau [rad/s], INDI through its rotational filter of cut-off f_c [Hz]
    (corner 2 pi f_c rad/s). A slowly varying disturbance d leaves an estimation error
    about d_dot / (corner), so the orientation errors scale as the inverse corners:
    ``2 pi f_c / lambda_tau``.
    """
    f_c = settings.filters.rotational_cutoff_hz
    return 2.0 * math.pi * f_c / settings.observer.torque_bandwidth


def _gap(means: Callable[[str, str], float], cases: Sequence[str], floor: float
         ) -> tuple[float, list[str]]:
    """Geometric mean over ``cases`` of RMS_R_ss(NDO) / RMS_R_ss(INDI) and the cases used."""
    ratios, used = [], []
    for c in cases:
        r = _ratio(means(c, NDO), means(c, INDI), floor)
        if math.isfinite(r) and r > 0:
            ratios.append(r)
            used.append(c)
    return (float(np.exp(np.mean(np.log(ratios)))) if ratios else math.nan), used


def _is_zero_cp(label: str) -> bool:
    name, _, value = label.partition("=")
    if name.strip() != "center_of_pressure":
        return False
    try:
        return all(float(x) == 0.0 for x in value.strip(" ()").split(","))
    except ValueError:
        return False


def orientation_finding(inputs: FindingInputs) -> Finding:
    """Where INDI's orientation advantage comes from: observer bandwidth against the filter
    cut-off, and the drag torque lever r_cp."""
    key, title = "orientation_source", "Where INDI's orientation advantage comes from"
    floor = inputs.thresholds.zero_floor
    cases = [c for c in MISMATCH_CASES if inputs.row(c, INDI) and inputs.row(c, NDO)]
    gap, used = _gap(lambda c, k: inputs.mean(c, k, "rms_R_ss"), cases, floor)
    if not used:
        return _missing(key, title, "no mismatch case with a finite RMS_R_ss of both laws")
    s = inputs.settings
    lam, fc = s.observer.torque_bandwidth, s.filters.rotational_cutoff_hz
    pred = linear_orientation_ratio(s)
    r_cp = float(np.linalg.norm(s.options.center_of_pressure))
    values = {"default.ratio": gap, "linear.ratio": pred, "lambda_tau": lam, "f_c": fc,
              "r_cp": r_cp}
    indi_deg = max(degrees(inputs.mean(c, INDI, "rms_R_ss")) for c in used)
    corner = 2 * math.pi * fc
    side = ("below" if lam < corner * (1 - 1e-9) else "above" if lam > corner * (1 + 1e-9)
            else "at")
    same = (": the same number in rad/s as f_c in Hz, a factor 2 pi apart"
            if math.isclose(lam, fc, rel_tol=1e-9) else "")
    text = (f"At steady state NDI+NDO's orientation error is {ratio_text(gap)} INDI's "
            f"(geometric mean over {_join(used)}; INDI at most {number(indi_deg, 2)} deg). "
            f"The NDO's torque bandwidth lambda = {number(lam, 3)} rad/s sits {side} INDI's "
            f"filter corner 2 pi f_c = {number(corner, 3)} rad/s (f_c = {number(fc, 3)} Hz"
            f"{same}), and the linear prediction of the ratio, 2 pi f_c / lambda, is "
            f"{ratio_text(pred)}")
    evidence = [Evidence(f"base campaign, {_join(used)}", "summary")]
    extra = []
    matched = inputs.variants.get("observer_matched")
    if matched is not None:
        g, u = _gap(lambda c, k: inputs.mean(c, k, "rms_R_ss", matched), cases, floor)
        values["matched.ratio"] = g
        extra.append(f"matched (lambda = 2 pi f_c) {ratio_text(g)}")
        evidence.append(Evidence("ablation `observer_matched`", "ablations"))
    if inputs.study is not None:
        for lab in inputs.study.labels[1:]:
            if not _is_zero_cp(lab):
                continue
            means = inputs.study.means.get(lab, {})
            # the steady-state error, else (a horizon without a steady-state window) the
            # full-horizon one
            metric = next((m for m in ("rms_R_ss", "rms_R") if any(
                math.isfinite(v) for (_, _, mm), v in means.items() if mm == m)), "rms_R_ss")
            ran = sorted({c for (c, _, m) in means if m == metric and c != "nominal"})
            at = [c for c in cases if c in ran] or ran
            g, u = _gap(lambda c, k: means.get((c, k, metric), math.nan), at, floor)
            values["r_cp0.ratio"] = g
            a = max((means.get((c, INDI, metric), math.nan) for c in at), default=math.nan)
            name = METRICS[metric][0]
            extra.append(f"at r_cp = 0 (default |r_cp| = {number(r_cp, 3)} m) "
                         + (f"{ratio_text(g)} on {name} over {_join(u)}" if math.isfinite(g)
                            else f"no ratio ({name} at the zero floor)" if math.isfinite(a)
                            else "no value at that point" if at
                            else "not run on a case with wind")
                         + (f", INDI's {name} at most {number(a, 3)}" if math.isfinite(a)
                            else ""))
            evidence.append(Evidence(f"verdict study point {lab}", "study_verdicts"))
    text += (": measured " + "; ".join(extra) + "." if extra else
             "; no ablation or study point varied the bandwidth or r_cp.")
    return Finding(key, title, text, tuple(evidence),
                   _changes(inputs, ["orientation_indi_lower_ss"]), values)


# ------------------------------------------------------------------ rule 3
#: the claim that reads the paper's mechanism for an underestimated inertia
MECHANISM = "underestimated_inertia_mechanism"


def _gain_mechanism(inputs: FindingInputs, values: dict) -> str:
    """The sentence on the paper's mechanism for an underestimated inertia (claim
    ``MECHANISM``): the inversion gains of the two cases, NDI+NDO's and INDI's orientation
    ratio raised-gain / lowered-gain case and the claim's verdict ("" without the claim)."""
    claim = _claim(inputs, MECHANISM)
    if claim is None or claim.verdict == NOT_EVALUATED:
        return ""
    v = claim.values
    # the gains the claim read (the cases' own inertia), else the paper's cases'
    gain = {c: v.get(f"{c}.inversion_gain", math.nan) for c in GAIN_CASES}
    if not all(math.isfinite(g) for g in gain.values()):
        gain = {c: inversion_gain(c) for c in GAIN_CASES}
    raised, lowered = sorted(GAIN_CASES, key=gain.__getitem__, reverse=True)
    ratios = {k: v.get(f"{raised}_over_{lowered}.{k}.rms_R", math.nan) for k in PAPER_CONTROLLERS}
    values.update({f"mechanism.{k}.rms_R.raised_over_lowered": r for k, r in ratios.items()})
    g_up, g_down = gain[raised], gain[lowered]
    return (f"The paper's mechanism for an underestimated inertia ({raised}: the inversion gain "
            f"J_n / J {ratio_text(g_up)} against {ratio_text(g_down)} in {lowered}, which "
            f"would amplify one torque error {ratio_text(g_up / g_down)}) {claim.verdict}: "
            f"NDI+NDO's RMS_R {raised} / {lowered} {ratio_text(ratios[NDO])}, INDI's "
            f"{ratio_text(ratios[INDI])}.")


def mismatch_finding(inputs: FindingInputs) -> Finding:
    """How much mass and inertia mismatch matters: light against heavy (the same breeze and
    sensors, the mismatch's sign flipped) per metric and law, and the mismatch map."""
    key, title = "mismatch", "How much mass and inertia mismatch matters"
    if not (inputs.row("light_model", INDI) and inputs.row("heavy_model", INDI)):
        return _missing(key, title, "the light and heavy model cases did not both run")
    light, heavy = inputs.case("light_model"), inputs.case("heavy_model")
    tol = inputs.thresholds.practical_threshold
    floor = inputs.thresholds.zero_floor
    values: dict[str, float] = {}
    moved, still = [], []
    for m, (name, unit) in METRICS.items():
        per_law = []
        for k in PAPER_CONTROLLERS:
            a, b = inputs.mean("light_model", k, m), inputs.mean("heavy_model", k, m)
            r = _ratio(a, b, floor)
            values[f"{k}.{m}.light_over_heavy"] = r
            values[f"{k}.{m}.light_minus_heavy"] = a - b
            per_law.append((k, r, a - b))
        big = [f"{inputs.label(k)} {ratio_text(r)} ({number(d, 3, exponent_range=None)}"
               f"{' ' + unit if unit else ''})" for k, r, d in per_law
               if math.isfinite(r) and abs(math.log(r)) >= math.log1p(tol)]
        if big:
            moved.append(f"{name} {', '.join(big)}")
        else:
            spread = max((abs(r - 1) for _, r, _ in per_law if math.isfinite(r)), default=0.0)
            still.append(f"{name} (within {number(100 * spread, 2)} %)")
    dm = (f"{_signed_pct(light.mass_variation)} against {_signed_pct(heavy.mass_variation)}"
          if light and heavy else "light vs heavy")
    text = (f"Light against heavy model (mass and inertia {dm}, the same wind and sensors): "
            + (f"by at least the practical threshold {number(100 * tol)} % moves "
               + "; ".join(moved) + " (light / heavy, and the difference)" if moved else
               f"no metric moves by the practical threshold {number(100 * tol)} %")
            + (f"; for both laws {_join(still)} do not." if still else "; every metric moves."))
    evidence = [Evidence("base campaign, light_model and heavy_model", "summary")]
    mechanism = _gain_mechanism(inputs, values)
    if mechanism:
        text += " " + mechanism
        evidence.append(Evidence(f"claim `{MECHANISM}`", "claims"))
    if inputs.mismatch:
        parts = []
        for m, (worst, n) in inputs.mismatch.items():
            values[f"map.{m}.max_relative"] = worst
            parts.append(f"{METRICS.get(m, (m,))[0]} " + (f"{number(100 * worst, 2)} %"
                                                         if worst > 0 else
                                                         "none above the map's floor"))
        text += (f" Between the laws, the mass x inertia map ({n} points) finds a largest "
                 f"relative difference INDI - NDI+NDO of " + ", ".join(parts) + ".")
        evidence.append(Evidence("mass x inertia mismatch map", "study_mismatch"))
    return Finding(key, title, text, tuple(evidence),
                   _changes(inputs, ["position_worse_mismatch_ss", "light_heavy_mirror",
                                     MECHANISM]), values)


# ------------------------------------------------------------------ rule 4
def accelerometer_bias_error(settings: Settings, case: Case) -> float:
    """|e_p| at steady state of a constant accelerometer bias b_a on all three body axes
    through the outer loop: ``|b_a K_p^-1 [1, 1, 1]|`` (the position loop settles where
    its acceleration command cancels the bias)."""
    kp = np.asarray(settings.gains.position, dtype=float)
    return float(abs(case.sensor.bias_acc) * np.linalg.norm(1.0 / kp))


def bad_sensor_finding(inputs: FindingInputs) -> Finding:
    """Which metrics do not depend on the law, and the bad-sensor position error against
    its closed form for each law that reads the accelerometer."""
    key, title = "law_independent", "Metrics that do not depend on the law"
    floor = inputs.thresholds.zero_floor
    tol = inputs.thresholds.practical_threshold
    values: dict[str, float] = {}
    same, differ = [], []
    cases = [c.name for c in inputs.cases]
    for m, (name, _) in METRICS.items():
        rs = [(_ratio(inputs.mean(c, NDO, m), inputs.mean(c, INDI, m), floor), c)
              for c in cases]
        rs = [(r, c) for r, c in rs if math.isfinite(r) and r > 0]
        if not rs:
            continue
        worst, at = max(rs, key=lambda rc: abs(math.log(rc[0])))
        values[f"{m}.worst_ratio"] = worst
        (same if abs(math.log(worst)) < math.log1p(tol) else differ).append(
            f"{name} ({ratio_text(worst)} at most)" if abs(math.log(worst)) < math.log1p(tol)
            else f"{name} (up to {ratio_text(worst)}, {at})")
    text = (f"Across the cases NDI+NDO / INDI stays within the practical threshold "
            f"{number(100 * tol)} % for {_join(same)}" if same else
            "No metric stays within the practical threshold between the laws")
    text += f", but not for {_join(differ)}." if differ else "."
    why = []
    p, p_ss = inputs.mean("nominal", INDI, "rms_p"), inputs.mean("nominal", INDI, "rms_p_ss")
    if math.isfinite(p) and math.isfinite(p_ss) and p_ss > floor:
        p0 = float(np.linalg.norm(inputs.settings.initial_position))
        values["nominal.rms_p_over_rms_p_ss"] = p / p_ss
        why.append(f"RMS_p is {ratio_text(p / p_ss)} RMS_p_ss at nominal: the transient from "
                   f"the initial offset |p0| = {number(p0, 3)} m, which the outer loop the "
                   "laws share (MODEL.md S7) sets, dominates it")
    shares = []
    T = inputs.settings.duration
    pf = inputs.settings.platform
    for c in inputs.cases:
        e = inputs.mean(c.name, INDI, "energy")
        if math.isfinite(e) and e > 0:
            shares.append(((pf.mass * (1 + c.mass_variation) * pf.gravity) ** 2 * T / e, c.name))
    if shares:
        lo, hi = min(shares), max(shares)
        values["hover_share.min"], values["hover_share.max"] = lo[0], hi[0]
        why.append(f"the hover thrust alone, (m g)^2 T, is {number(100 * lo[0], 2)} % "
                   f"({lo[1]}) to {number(100 * hi[0], 2)} % ({hi[1]}) of INDI's E_w, and "
                   "the rest is the drag of the wind and the path's acceleration, which either law "
                   "must command alike")
    if why and same:
        text += " Why: " + "; ".join(why) + "."
    evidence = [Evidence("base campaign, every case", "summary")]
    bad = inputs.case("bad_sensors")
    if bad is not None and bad.sensor.bias_acc != 0:
        closed = accelerometer_bias_error(inputs.settings, bad)
        values["bad_sensors.closed_form"] = closed
        parts = []
        for k, (label, reads) in (inputs.laws or {INDI: ("INDI", (ACCELEROMETER,)),
                                                  NDO: ("NDI+NDO", (ACCELEROMETER,))}).items():
            x, x0 = inputs.mean("bad_sensors", k, "rms_p_ss"), inputs.mean("nominal", k,
                                                                            "rms_p_ss")
            if not math.isfinite(x):
                continue
            if ACCELEROMETER in reads:
                excess = math.sqrt(max(x * x - (x0 * x0 if math.isfinite(x0) else 0.0), 0.0))
                values[f"{k}.bad_sensors.excess"] = excess
                parts.append(f"{label} {number(excess, 3)} m ({ratio_text(excess / closed)})")
            else:
                values[f"{k}.bad_sensors.rms_p_ss"] = x
                parts.append(f"{label}, which does not read it, RMS_p_ss {number(x, 3)} m")
        text += (f" With bad sensors the accelerometer bias b_a = {number(bad.sensor.bias_acc)} "
                 f"m/s^2 on each axis sets the steady-state position error |b_a K_p^-1 [1 1 1]| "
                 f"= {number(closed, 3)} m; the excess over nominal, sqrt(RMS_p_ss^2 - "
                 f"nominal^2), is " + "; ".join(parts) + ".")
        evidence.append(Evidence("base campaign, bad_sensors and nominal", "summary"))
    return Finding(key, title, text, tuple(evidence),
                   _changes(inputs, ["comparable_position_bad_sensors_wind_ss",
                                     "bad_sensors_degrade_similarly"]), values)


# ------------------------------------------------------------------ rule 5
def feasibility_finding(inputs: FindingInputs) -> Finding:
    """Whether any case could be flown by a real vehicle (the feasibility section)."""
    key, title = "feasibility", "Could a real vehicle fly the cases?"
    vs = inputs.vehicle
    if not vs or not vs.get("rows"):
        return _missing(key, title, "the feasibility table was not computed")
    rows = vs["rows"]
    cap = vs["capability"]
    flyable = sorted({r["case"] for r in rows if r["verdict"] == "within"},
                     key=[r["case"] for r in rows].index)
    beyond = sum(r["runs_beyond"] for r in rows if r["runs_beyond"] > 0)
    done = sum(r["runs_done"] for r in rows)
    peak = [r["force_peak_ratio"] for r in rows if math.isfinite(r["force_peak_ratio"])]
    torque = [r["torque_peak_ratio"] for r in rows if math.isfinite(r["torque_peak_ratio"])]
    values = {"runs_beyond": float(beyond), "runs_done": float(done),
              "cases_within": float(len(flyable))}
    if flyable:
        text = f"Within the rotor limits (thrust-to-weight {number(cap['thrust_to_weight'])}): " \
               f"{_join(flyable)}; {beyond} of {done} runs ask for more than the rotors give."
    else:
        text = (f"No case could be flown by the thrust-to-weight-"
                f"{number(cap['thrust_to_weight'])} version of the platform: {beyond} of "
                f"{done} runs ask for more than its rotors give")
        if peak:
            text += (f" (peak |F| {number(min(peak), 3)} to {number(max(peak), 3)} times the "
                     f"{number(cap['thrust_max'], 3)} N the rotors give"
                     + (f", peak |tau| up to {number(max(torque), 3)} times the smallest "
                        f"torque capability" if torque else "") + ")")
        text += "."
    evidence = [Evidence("base campaign against the rotor limits", "vehicle")]
    real = inputs.variants.get("realistic_vehicle")
    if real is not None:
        n = sum(int(r["n_reps"]) for r in real)
        div = sum(int(r["n_diverged"]) for r in real)
        values["realistic.n_diverged"] = float(div)
        text += (f" With the limits, rotor lag and latency modelled (ablation "
                 f"`realistic_vehicle`) {div} of {n} runs diverged.")
        evidence.append(Evidence("ablation `realistic_vehicle`", "ablations"))
    return Finding(key, title, text, tuple(evidence), _changes(inputs, ["all_stable"]), values)


# ------------------------------------------------------------------ rule 6
def laws_finding(inputs: FindingInputs) -> Finding:
    """The best law per case and metric across every registered law, and what it reads."""
    key, title = "best_law", "The best law per case and metric"
    if len(inputs.laws) < 2:
        return _missing(key, title, "fewer than two laws were compared")
    values: dict[str, float] = {}
    parts = []
    true_state = set()
    for m in ("rms_p_ss", "rms_R_ss", "energy"):
        wins: dict[str, list[str]] = {}
        for c in inputs.cases:
            vals = {k: inputs.mean(c.name, k, m) for k in inputs.laws}
            vals = {k: v for k, v in vals.items() if math.isfinite(v)}
            if not vals:
                continue
            low = min(vals.values())
            tie = max(EQUIVALENCE_RELATIVE_TOLERANCE * abs(low), EQUIVALENCE_TOLERANCE)
            best = [k for k, v in vals.items() if v - low <= tie]
            every = len(best) == len(vals) > 1
            who = ("every law (a tie)" if every else
                   " and ".join(inputs.label(k) for k in best))
            wins.setdefault(who, []).append(c.name)
            for k in best:
                values[f"{c.name}.{m}.best.{k}"] = vals[k]
                if TRUE_STATE in inputs.laws[k][1] and not every:
                    true_state.add(k)
        parts.append(f"{METRICS[m][0]}: " + "; ".join(
            f"{who} in {len(cs)} of {len(inputs.cases)} ({_join(cs)})"
            for who, cs in sorted(wins.items(), key=lambda kv: -len(kv[1]))))
    text = "Lowest mean per case among " + ", ".join(inputs.label(k) for k in inputs.laws) \
        + ": " + " | ".join(parts) + "."
    if true_state:
        noisy = inputs.settings.options.noisy_state_feedback
        text += (" " + _join([inputs.label(k) for k in sorted(true_state)])
                 + (" read the fed-back (gyro) rate and the true velocity"
                    if noisy else " read the true velocity and rate, which no IMU error "
                    "reaches (noisy_state_feedback = false)") + ": an advantage of what they "
                 "are given, not of the law.")
    evidence = [Evidence("base campaign, every law", "laws")]
    changes = []
    for law in dict.fromkeys(r["controller"] for r in inputs.tradeoff if r["controller"] != INDI):
        rs = [r for r in inputs.tradeoff if r["controller"] == law
              and math.isfinite(float(r.get("ratio_rms_R", math.nan)))]
        if not rs:
            continue
        lo = min(rs, key=lambda r: r["ratio_rms_R"])
        hi = max(rs, key=lambda r: r["ratio_rms_R"])
        below = sum(r["ratio_rms_R"] < 1.0 for r in rs)
        changes.append(f"{inputs.label(law)} x{number(lo['ratio_rms_R'], 3)} to "
                       f"x{number(hi['ratio_rms_R'], 3)}, below INDI at {below} of {len(rs)}")
    if changes:
        evidence.append(Evidence("robustness-bandwidth trade-off study", "study_tradeoff"))
        how = ("Over the observer bandwidth and filter cut-off grid of the trade-off study "
               "RMS_R / INDI runs: " + "; ".join(changes) + ".")
    else:
        how = "No trade-off study ran, so no bandwidth or cut-off was varied for the laws."
    return Finding(key, title, text, tuple(evidence), how, values)


#: the rules, in the order of the report's findings
RULES: tuple[Callable[[FindingInputs], Finding], ...] = (
    nominal_finding, orientation_finding, mismatch_finding, bad_sensor_finding,
    feasibility_finding, laws_finding)
FINDING_KEYS = ("nominal_equivalence", "orientation_source", "mismatch", "law_independent",
                "feasibility", "best_law")


def compute_findings(inputs: FindingInputs,
                     rules: Sequence[Callable[[FindingInputs], Finding]] = RULES
                     ) -> list[Finding]:
    """Every rule's finding, in order; a rule that fails is reported as not evaluated."""
    if not isinstance(inputs, FindingInputs):
        raise ValueError(f"inputs must be a FindingInputs, got {type(inputs).__name__}")
    out = []
    for rule, key in zip(rules, FINDING_KEYS + tuple(r.__name__ for r in rules[6:])):
        try:
            out.append(rule(inputs))
        except (KeyError, ValueError, ZeroDivisionError) as exc:
            out.append(_missing(key, key.replace("_", " "), f"{type(exc).__name__}: {exc}"))
    return out
