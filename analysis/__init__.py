"""Analyses built on the model, in rooms that import downwards only (floor by floor):

0. ``outputs`` (atomic files, CSV tables, manifests, JSON), ``format`` (how every number is
   printed), ``progress`` (the progress bar), ``statistics`` (paired and Welch
   differences);
1. ``campaign/``: running campaigns (cases and scenario files, the runner, size limits,
   the options of the commands that run them);
2. the analyses, which compute results (plain data, dataclasses, arrays) and write no
   prose: ``symbolic`` (sympy), ``frequency``, ``linear``, ``claims`` (with its parts
   ``claim_parts``, ``claim_checks`` and ``claim_rows``), ``findings`` (rules over the
   report's results);
3. ``studies/``: sweep files, the Dask sweep runner and its Zarr store, the three studies'
   designs, reductions and runs;
4. ``report/``: the report's orchestration, its sections, figures and context, and the
   analyses' prose and figures;
5. ``commands/`` (one module per sub-command of ``indindo``), ``cli`` (the entry point),
   ``bench`` (``indindo bench``), ``bench_startup`` (its start-up figures) and
   ``bench_flyable`` (its flyable-campaign figures).

A room imports its own floor and those below, never one above. Heavy packages are
imported where they are used: matplotlib in the figure modules, python-control
(``blocks._lazy``) by the analyses that build transfer functions and loops, sympy by
``symbolic``, scipy.stats when a claim's quantile is computed, Dask, xarray and Zarr by
the sweeps; so a command imports only what it runs.
"""
