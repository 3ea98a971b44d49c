"""Sweeps and the studies built on them (MODEL.md S17).

- ``sweep_file``: sweep files (TOML): factors, levels and a design, every point checked;
- ``plan``: a sweep's points and its tasks, cut before any work;
- ``tasks``: one task, whole realisations of one point on the fast engine (what a Dask
  worker runs);
- ``store``: the sweep's Dataset and its resumable Zarr store;
- ``sweep``: ``run_sweep`` on Dask (or in this process), its clients and checkpoints;
- ``overhead``: what the cluster costs against the engine alone (``indindo bench``);
- ``designs``: the three studies' sizes, presets and sweep files;
- ``reductions``: the studies' tables and maps, pure functions of a sweep's Dataset;
- ``run``: the studies run and reduced, one client for all of them.
"""
