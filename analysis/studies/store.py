"""A sweep's results: its labelled Dataset and the resumable Zarr store that holds it.

The store is created first, NaN-filled, with a ``done`` flag per task; finished tasks are
written from the client, the one writer (their points' data, then their flags); the
claims are written when every task is done and the store is then marked complete.
``dataset_rows`` reads one point back as a campaign's rows.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import uuid
from pathlib import Path
from typing import Sequence

import numpy as np

from ..claims import CLAIM_KEYS, VERDICT_CODES
from ..outputs import git_commit, machine_kind, package_versions, utc_now
from .plan import Plan, Task
from .tasks import variables

__all__ = ["STORE_NAME", "Store", "build_dataset", "claim_keys", "dataset_rows",
           "open_store", "sweep_attributes", "verdict_codes"]

#: the Zarr store under the output folder
STORE_NAME = "sweep.zarr"
#: elements per chunk of a data variable in the store (64 kB of floats)
_CHUNK_ELEMENTS = 8192


def claim_keys() -> tuple[str, ...]:
    """The claims evaluated per point, in ``analysis.claims`` order."""
    return tuple(CLAIM_KEYS)


def verdict_codes() -> dict[str, int]:
    """verdict text -> code (``claims.VERDICT_CODES``)."""
    return {str(k): int(v) for k, v in VERDICT_CODES.items()}


def dataset_rows(dataset, point: int) -> list[dict]:
    """One point of a sweep's Dataset (or its store) as ``CampaignResult.rows``: one row
    per (case, rep, controller) that ran, in the campaign's order, with every metric
    column (``diverged`` a bool), e.g. to evaluate the claims with other thresholds."""
    reference = str(dataset.attrs["reference"])
    names = variables(reference)
    at = dataset.isel(point=point)
    values = {name: np.asarray(at[name].values) for name in names}
    n_real = np.asarray(at["n_realisations"].values)
    union = [str(c) for c in dataset["controller"].values]
    spec = json.loads(dataset.attrs["spec_json"])
    controllers = spec["controllers"]
    for f in spec["factors"]:
        if f["path"] == "controllers":  # the point's own set, in its order
            controllers = str(at[f["name"]].values).split(",")
    rows = []
    for c, case in enumerate(str(x) for x in dataset["case"].values):
        for r in range(int(n_real[c])):
            for ctrl in controllers:
                k = union.index(ctrl)
                row = {"case": case, "controller": ctrl, "rep": r}
                row.update({n: float(values[n][c, k, r]) for n in names})
                row["diverged"] = bool(row["diverged"] == 1.0)
                row["lost"] = bool(row.get("lost", 0.0) == 1.0)
                rows.append(row)
    return rows


def _coordinate(plan: Plan, name: str) -> np.ndarray:
    """A factor's values along ``point``: numbers as floats (NaN: the base's own value;
    integers as int64 when always set), booleans as bool when always set, everything else
    (vectors, controller sets, strings) as its TOML text (``default`` when unset)."""
    from ..campaign.scenarios import toml_value

    f = plan.spec.factor(name)
    values = [pt[name] for pt in plan.points]
    if f.kind in ("real", "integer"):
        if f.kind == "integer" and all(v is not None for v in values):
            return np.array(values, dtype=np.int64)
        return np.array([math.nan if v is None else float(v) for v in values])
    if f.kind in ("bool", "switch") and all(v is not None for v in values):
        return np.array(values, dtype=bool)
    if f.kind == "controllers":
        return np.array([",".join(v) for v in values], dtype=object)
    return np.array(["default" if v is None else
                     toml_value(list(v) if isinstance(v, tuple) else v) for v in values],
                    dtype=object)


def build_dataset(plan: Plan, data: np.ndarray, claims: tuple[np.ndarray, ...] | None,
                  done: np.ndarray, attrs: dict):
    """The labelled Dataset of a sweep from its arrays (the store holds the same)."""
    import xarray as xr

    dims = ("point", "case", "controller", "rep")
    names = variables(plan.spec.reference)
    keys = claim_keys()
    P = len(plan.points)
    verdict, effect, t = claims if claims is not None else (
        np.full((P, len(keys)), -1, np.int8), np.full((P, len(keys)), math.nan),
        np.full((P, len(keys)), math.nan))
    data_vars = {name: (dims, data[i]) for i, name in enumerate(names)}
    data_vars["n_realisations"] = (("point", "case"), plan.n_realisations.astype(np.int64))
    data_vars["claim_verdict"] = (("point", "claim"), verdict)
    data_vars["claim_effect"] = (("point", "claim"), effect)
    data_vars["claim_t"] = (("point", "claim"), t)
    data_vars["done"] = (("task",), done)
    coords = {"point": np.arange(P), "case": np.array(plan.spec.cases, dtype=object),
              "controller": np.array(plan.controller_union, dtype=object),
              "rep": np.arange(plan.n_rep), "claim": np.array(keys, dtype=object),
              "task": np.arange(len(plan.tasks)),
              "case_index": ("case", np.array([cc.index for cc in plan.cases[0]], np.int64)),
              "task_point": ("task", np.array([tk.point for tk in plan.tasks], np.int64))}
    for f in plan.spec.factors:
        coords[f.name] = ("point", _coordinate(plan, f.name))
    return xr.Dataset(data_vars, coords=coords, attrs=dict(attrs))


def sweep_attributes(plan: Plan) -> dict:
    """What the store says about a sweep: the spec (TOML and canonical JSON), its digest,
    the seed, versions, the task layout; ``complete`` is set when every task is done."""
    import dask
    import distributed
    import xarray
    import zarr

    versions = package_versions()
    versions.update({"dask": dask.__version__, "distributed": distributed.__version__,
                     "xarray": xarray.__version__, "zarr": zarr.__version__})
    codes = verdict_codes()
    return {"spec": plan.spec.text, "spec_json": json.dumps(plan.spec.canonical(),
                                                            sort_keys=True),
            "spec_digest": plan.spec.digest, "seed": int(plan.spec.seed),
            "reference": plan.spec.reference, "design": plan.spec.design,
            "engine": "fast", "task_lanes": int(plan.task_lanes),
            "n_tasks": len(plan.tasks),
            "claim_verdicts": json.dumps({str(c): v for v, c in codes.items()}),
            "versions": json.dumps(versions), "machine": json.dumps(machine_kind()),
            "git_commit": git_commit() or "",
            "started": utc_now(), "finished": "", "complete": False}


# ---------------------------------------------------------------- the store
class Store:
    """The Zarr store of one sweep: created NaN-filled, then finished tasks' regions."""

    def __init__(self, path: Path):
        import zarr

        self.path = path
        self.group = zarr.open_group(str(path), mode="r+")
        self._arrays: dict = {}

    def array(self, name: str):
        if name not in self._arrays:  # opening reads its metadata: once
            self._arrays[name] = self.group[name]
        return self._arrays[name]

    @staticmethod
    def create(path: Path, dataset) -> "Store":
        """Write the NaN-filled Dataset to a temporary name and rename it into place."""
        chunks = {}
        point_size = int(np.prod(dataset["rms_p"].shape[1:])) or 1
        per_chunk = max(1, min(dataset.sizes["point"], _CHUNK_ELEMENTS // point_size))
        for name, var in dataset.data_vars.items():
            if var.dims[:1] == ("point",):
                chunks[name] = {"chunks": (per_chunk,) + var.shape[1:]}
        tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.partial")
        try:
            dataset.to_zarr(str(tmp), mode="w", consolidated=False, encoding=chunks)
            os.replace(tmp, path)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return Store(path)

    def attrs(self) -> dict:
        return dict(self.group.attrs)

    def read(self, name: str) -> np.ndarray:
        return np.asarray(self.array(name)[...])

    def write_tasks(self, plan: Plan, tasks: Sequence[Task], data: np.ndarray,
                    done: np.ndarray) -> None:
        """The points of finished tasks, every variable, then the ``done`` flags.

        The points are written whole, in runs of consecutive points: what the arrays hold
        there is what the store held plus the finished tasks, so a point's other tasks
        keep their values (or their NaN).
        """
        points = sorted({t.point for t in tasks})
        runs: list[list[int]] = []
        for p in points:
            if runs and p == runs[-1][1]:
                runs[-1][1] = p + 1
            else:
                runs.append([p, p + 1])
        for i, name in enumerate(variables(plan.spec.reference)):
            for lo, hi in runs:
                self.array(name)[lo:hi] = data[i, lo:hi]
        self.array("done")[...] = done

    def finish(self, claims: tuple[np.ndarray, ...], finished: str) -> None:
        for name, values in zip(("claim_verdict", "claim_effect", "claim_t"), claims):
            self.array(name)[...] = values
        self.group.attrs.update({"finished": finished, "complete": True})


def open_store(out: Path, plan: Plan, dataset):
    """The store of this sweep under ``out``: resumed when it holds the same spec."""
    path = Path(out) / STORE_NAME
    if not path.exists():
        Path(out).mkdir(parents=True, exist_ok=True)
        return Store.create(path, dataset), False
    try:
        store = Store(path)
        attrs = store.attrs()
    except Exception as exc:  # not a Zarr group: refuse rather than overwrite it
        raise ValueError(f"--out: {str(path)!r} exists and is not a sweep store "
                         f"({' '.join(str(exc).split())})") from None
    digest = attrs.get("spec_digest")
    if digest != plan.spec.digest:
        raise ValueError(f"--out: {str(path)!r} holds another sweep (spec digest "
                         f"{str(digest)[:12]}, this file's {plan.spec.digest[:12]}); give "
                         f"another folder or remove it")
    return store, True
