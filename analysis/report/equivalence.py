"""The symbolic analysis' section of the report (``analysis.symbolic``): the exact gap of
INDI and NDI+NDO in continuous time, as implemented, and the allocation's determinant."""

from __future__ import annotations

from pathlib import Path

from indindo.blocks.parameters import DEFAULT_SETTINGS, Settings

from ..format import general, number, scientific
from ..outputs import atomic_write
from ..symbolic import ROUNDING_GAP, run_all

__all__ = ["write_section"]


def _fmt(x: float) -> str:
    """``format.number`` at three significant digits, the exponent as ``g`` decides."""
    return number(x, 3, exponent_range=None)


def write_section(out_dir: Path, results: dict | None = None, *,
                  settings: Settings = DEFAULT_SETTINGS, n_steps: int = 400) -> Path:
    """Write the report's equivalence section to ``out_dir / "equivalence.md"``.

    Parameters
    ----------
    out_dir : directory (created if missing).
    results : the output of ``run_all``; computed here when None.
    settings, n_steps : used only when ``results`` is None.

    Returns
    -------
    Path of the written file.
    """
    results = run_all(settings, n_steps) if results is None else results
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    al, ob = results["allocation"], results["observer"]
    n_pass = sum(c["passed"] for c in results["checks"])
    L = []
    L.append("## Equivalence of INDI and NDI+NDO: the exact gap\n")
    L.append(f"All {n_pass} of {len(results['checks'])} symbolic identities below reduce to "
             "zero in sympy (`indindo equivalence`; tests in `tests/test_symbolic.py`).\n")
    L.append("### 1. Continuous time\n")
    L.append("For $\\dot y = a(x) + A(x)u + d$ with NDI+NDO "
             "$u_{NDO}=A^{-1}(\\nu-a-\\hat d)$ and INDI $u_{INDI}=u_f+A^{-1}(\\nu-\\dot y_f)$, "
             "adding and subtracting $\\dot y_f - A u_f$ and substituting the input-output "
             "dynamics gives, with no approximation,\n")
    L.append("$$u_{NDO}-u_{INDI}=A^{-1}(\\varepsilon_f-\\varepsilon_d)+(u-u_f).$$\n")
    L.append("The only approximate step is dropping $u-u_f$, the input increment over one "
             "sample. The steps, checked for explicit $2\\times2$ and $6\\times6$ matrices:\n")
    L.append("| step | identity | assumption | method | ok |\n|---|---|---|---|---|")
    for c in results["checks"]:
        if c["key"].startswith("C"):
            L.append(f"| {c['key']} | ${c['latex']}$ | {c['assumption']} | {c['method']} | "
                     f"{'yes' if c['passed'] else '**no**'} |")
    L.append("\n### 2. The laws as implemented (MODEL.md S8, S9), exactly\n")
    L.append("With $S_k=\\mathrm{blkdiag}(R_k^\\top, I_3)$ and $g(\\Omega)=\\Omega\\times J_n"
             "\\Omega$, the wrench gap at every step is\n")
    L.append("$$w_{NDO,k}-w_{INDI,k}=S_k\\,(r_{INDI,k}-\\hat d_k),\\qquad r_{INDI,k}="
             "\\begin{bmatrix}m_n(a_{f,k}+g e_3)-R_kF_{f,k}\\\\ J_n\\dot\\Omega_{f,k}+"
             "g(\\Omega_k)-\\tau_{f,k}\\end{bmatrix},$$\n")
    L.append("where $r_{INDI}$ is the observer's own residual formula applied to INDI's "
             "filtered pair $(\\dot y_f, w_f)$: INDI's implicit disturbance estimate, in the "
             "units of $\\hat d$. It splits exactly into\n")
    L.append("$$r_{INDI,k}-\\hat d_k=\\underbrace{\\mathrm{LPF}_\\phi(r)_k-O_\\psi(r)_k}"
             "_{\\text{two filters, same raw residual}}+\\underbrace{\\mathrm{LPF}(RF_b)_k-"
             "R_k\\mathrm{LPF}(F_b)_k}_{c_R:\\ \\text{attitude varies}}+\\underbrace{g(\\Omega_"
             "{m,k})-\\mathrm{LPF}(g(\\Omega_m))_k}_{\\text{gyro term varies}}+\\underbrace{g("
             "\\Omega_k)-g(\\Omega_{m,k})}_{\\text{true vs measured rate}}+\\underbrace{"
             "\\mathrm{blkdiag}(R_k,I)(\\mathrm{LPF}(w_{\\cdot-1})_k-w_{f,k})}_{\\sigma:\\ "
             "\\text{zero if synchronised}}$$\n")
    L.append("The raw residual is $r_F=(m_n/m-1)RF_b+(m_n/m)d_F+m_n(b_a\\mathbf 1+n_a)$, "
             "$r_\\tau=(J_n-J)\\dot\\Omega+J_n(D\\Omega_m-\\dot\\Omega)+g(\\Omega_m)-\\Omega"
             "\\times J\\Omega+\\tau_{ext}$ (mass/inertia mismatch, wind, IMU errors, and the "
             "backward-difference error of the gyro derivative). The two estimators differ "
             "by the band-pass $G_\\phi-O_\\psi=(\\psi-\\phi)(1-z^{-1})/((1-\\phi z^{-1})"
             "(1-\\psi z^{-1}))$ (zero DC gain, zero when $\\psi=\\phi$), plus the initial-"
             "state transient $\\phi^{k+1}r_0$ because $\\hat d_{-1}=0$ while the filters "
             "start from their first sample.\n")
    L.append("| step | identity | assumption | ok |\n|---|---|---|---|")
    for c in results["checks"]:
        if c["key"].startswith("D"):
            L.append(f"| {c['key']} | ${c['latex']}$ | {c['assumption']} | "
                     f"{'yes' if c['passed'] else '**no**'} |")
    L.append("\n**Shadow evaluation.** One controller flies; the other law runs on the same "
             "state and measurements (`diagrams.shadow.shadow_run`). The formula matches "
             "the simulated difference:\n")
    L.append("| scenario | steps | max gap | max gap, 2nd half | formula abs. err. | "
             "formula rel. err. | parts rel. err. | filters | c_R | gyro var. | gyro meas. | "
             "sigma |\n|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results["gap"]:
        pm = r["parts_max"]
        at_rounding = r["max_gap"] < ROUNDING_GAP
        rel = ("n/a" if at_rounding else _fmt(r["formula_rel_error"]),
               "n/a" if at_rounding else _fmt(r["parts_rel_error"]))
        L.append(f"| {r['label']} | {r['n_steps']} | {_fmt(r['max_gap'])} | "
                 f"{_fmt(r['late_max_gap'])} | {_fmt(r['formula_abs_error'])} | "
                 f"{rel[0]} | {rel[1]} | "
                 + " | ".join(_fmt(pm[n]) for n in ("filter_difference", "rotation",
                                                    "gyro_variation", "gyro_measurement",
                                                    "sync")) + " |")
    L.append("\n(gap and parts: largest entry over the run, N or N m, in wrench space; "
             "a relative error is not meaningful when the gap itself is at rounding level.)\n")
    for r in results["gap"]:
        if "step1_closed_form_error" in r:
            L.append(f"Without synchronisation, nominal: at step 1 the gap equals "
                     f"$\\phi(w_{{hover}}-w_0)$ to {_fmt(r['step1_closed_form_error'])} "
                     f"(largest entry {_fmt(max(abs(v) for v in r['step1_gap']))}).")
        if "transient_rel_error" in r:
            L.append(f"With $\\lambda=2\\pi f_c$ the filter part equals the transient "
                     f"$\\phi^{{k+1}}r_0$ to {_fmt(r['transient_rel_error'])} relative.")
    L.append("\n### 3. Allocation\n")
    L.append("$$\\det F(\\alpha,\\beta)=-54\\,c_f^3\\cos\\alpha\\cos\\beta\\,"
             "(c_f l\\sin\\alpha+c_t\\cos\\alpha\\cos\\beta)\\,(c_f l\\sin\\alpha\\cos\\alpha"
             "\\cos\\beta-c_t(1-\\cos^2\\alpha\\cos^2\\beta))^2$$\n")
    roots = al["under_actuated_alpha_deg_by_beta_deg"]
    L.append("Under-actuated (det F = 0) at $\\cos\\alpha=0$, $\\cos\\beta=0$, and on the "
             "curves $P_1=0$, $P_2=0$; $\\alpha=\\beta=0$ is a double root of $P_2$ "
             f"(numeric rank {al['rank_zero_tilt']}). Radial tilts where the platform loses "
             "rank, for this platform's $c_f, c_t, l$:\n")
    for b, alphas in roots.items():
        L.append(f"- $\\beta={b}^\\circ$: $\\alpha\\in\\{{"
                 + ", ".join(f"{general(a, 4)}^\\circ" for a in alphas) + "\\}$")
    L.append(f"\nAt $(\\alpha,\\beta)=({general(al['alpha_deg'])}^\\circ,"
             f"{general(al['beta_deg'])}^\\circ)$: "
             f"$\\det F$ = {scientific(al['det_symbolic'], 6)} (sympy) vs "
             f"{scientific(al['det_numpy'], 6)} (numpy), "
             f"rank {al['rank']}, condition number {general(al['cond'], 3)}.\n")
    L.append("### What this means in practice\n")
    L.append("The two controllers are the same controller whenever INDI's filtered "
             "acceleration residual and the observer's estimate coincide: INDI is an "
             "observer-based NDI whose disturbance estimate is the low-pass of the same "
             "residual the NDO uses. In the nominal case that residual is zero, so any "
             "filter or observer gives the same wrench (to rounding, first rows of the "
             "table). Once the residual is non-zero (model mismatch, wind, IMU bias and "
             "noise) the commands differ by a band-pass-filtered version of that residual "
             "(zero DC gain): a constant disturbance leaves no lasting gap, a changing one "
             "does, and so does the start-up, because the observer starts from zero while "
             "INDI's filters start from their first sample (compare the largest gap with "
             "the largest over the second half of each run in the table). The knob is the "
             f"observer bandwidth against the filter cut-off: the toolkit's defaults "
             f"($\\lambda_F$={general(ob['lambda_F'])}, "
             f"$\\lambda_\\tau$={general(ob['lambda_tau'])} rad/s) "
             f"are not the filters' $2\\pi f_c$={general(ob['two_pi_fc_F'], 4)}, "
             f"{general(ob['two_pi_fc_tau'], 4)} rad/s; matching them and starting the observer "
             "from the first residual leaves only the small attitude and gyro terms. "
             "The second knob is synchronisation: feeding INDI the unfiltered last wrench "
             "while its acceleration is filtered breaks the equivalence even with no "
             "disturbance at all, by the filter's lag on every wrench change.\n")
    return atomic_write(Path(out_dir) / "equivalence.md", "\n".join(L) + "\n")
