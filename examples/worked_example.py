"""Worked example: the two loops of Fig. 1, one case, both engines, a python-control plot.

Run from the repository root::

    .venv/bin/python examples/worked_example.py                  # writes out/worked_example.png
    .venv/bin/python examples/worked_example.py fig.png --case extreme_wind --duration 0.5

It builds the INDI and NDI+NDO loops as python-control systems and lists their blocks,
simulates one realisation of a case with the fast engine (both controllers) and with
python-control's ``input_output_response`` (INDI), checks that the two engines agree,
plots the tracking errors with ``TimeResponseData.plot()`` and prints the metrics of
docs/MODEL.md S12.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # the figure goes to a file; no window needed

import control as ct  # noqa: E402

from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS  # noqa: E402
from indindo.diagrams import make_indi_loop, make_ndi_ndo_loop, simulate_control  # noqa: E402
from indindo.diagrams.fast import simulate_fast  # noqa: E402
from indindo.diagrams.metrics import rms_wrench_difference, run_metrics  # noqa: E402


def describe(loop: ct.InterconnectedSystem) -> None:
    """Print a loop's size and, per block, its inputs, outputs and states."""
    print(f"{loop.name}: {loop.ninputs} inputs, {loop.noutputs} outputs, "
          f"{loop.nstates} states, Ts = {loop.dt:g} s")
    for block in loop.syslist:
        print(f"  {block.name:<14} {block.ninputs:3d} in {block.noutputs:3d} out "
              f"{block.nstates:3d} states")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("figure", nargs="?", type=Path, default=Path("out/worked_example.png"),
                        help="where to save the figure (default out/worked_example.png)")
    parser.add_argument("--case", default="light_model", choices=sorted(CASES),
                        help="a paper case (default light_model)")
    parser.add_argument("--duration", type=float, default=0.2,
                        help="horizon T [s] (default 0.2)")
    args = parser.parse_args(argv)
    settings = replace(DEFAULT_SETTINGS, duration=args.duration)
    case = CASES[args.case]

    # 1. the loops: python-control systems built with ct.interconnect
    for make in (make_indi_loop, make_ndi_ndo_loop):
        describe(make(settings, case))

    # 2. one realisation (seed 0, rep 0) with the fast engine, both controllers ...
    runs = {ctrl: simulate_fast(ctrl, case, settings) for ctrl in ("indi", "ndi_ndo")}
    # ... and the INDI loop again with python-control itself (the slow reference)
    start = time.perf_counter()
    reference = simulate_control("indi", case, settings)
    print(f"\n{settings.n_steps} steps of case {case.name!r}; python-control took "
          f"{time.perf_counter() - start:.1f} s")
    gap = abs(reference["w"] - runs["indi"]["w"]).max()
    print(f"fast vs python-control engine, INDI: max |w difference| = {gap:.3g} N (N m)")

    # 3. plot with python-control: a run converts to ct.TimeResponseData
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    cplt = None
    for run in runs.values():
        cplt = run.to_response(["e_p", "e_R"]).plot()  # a second call overlays
    cplt.set_plot_title(f"Tracking errors, case {case.name}, T = {args.duration:g} s")
    cplt.figure.savefig(args.figure, dpi=100)
    print(f"figure: {args.figure}")

    # 4. the metrics of S12
    print(f"\n{'controller':<10} {'RMS_p [m]':>10} {'RMS_R':>10} {'RMS_p_ss':>10} "
          f"{'RMS_R_ss':>10} {'E_w':>10}")
    for ctrl, run in runs.items():
        m = run_metrics(run["e_p"], run["e_R"], run["w"], sample_time=settings.sample_time,
                        steady_state_start=settings.steady_state_start)
        cells = [f"{m[k]:10.4g}" for k in ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy")]
        print(f"{ctrl:<10} " + " ".join(cells))
    if settings.duration <= settings.steady_state_start:
        print(f"(steady-state RMS is NaN: the horizon ends before t_ss = "
              f"{settings.steady_state_start:g} s)")
    dw = rms_wrench_difference(runs["indi"]["w"], runs["ndi_ndo"]["w"])
    print(f"RMS_dw (INDI vs NDI+NDO wrench) = {dw:.4g}")
    return 0 if math.isfinite(dw) else 1


if __name__ == "__main__":
    raise SystemExit(main())
