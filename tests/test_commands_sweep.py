"""``indindo sweep``: a sweep file run into a complete store."""

import xarray as xr

from indindo.analysis.studies.store import STORE_NAME


# two cases (one deterministic), 2 reps, a 0.01 s horizon: 4 points of 3 realisations
SPEC_TEXT = """
[sweep]
cases = ["nominal", "light_model"]
reps = 2
seed = 3
duration = 0.01

[[factor]]
path = "observer.bandwidth_factor"
levels = [0.5, 1.0]

[[factor]]
path = "controllers"
levels = ["indi,ndi_ndo", "indi,ndi,ndi_ndo"]
"""


def test_command_writes_a_complete_store(tmp_path, capsys):
    from indindo.analysis.cli import main

    path = tmp_path / "tiny.toml"
    path.write_text(SPEC_TEXT.replace('levels = [0.5, 1.0]', 'levels = [0.5]')
                    .replace('levels = ["indi,ndi_ndo", "indi,ndi,ndi_ndo"]',
                             'levels = ["indi,ndi_ndo"]'))
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0"])
    stored = xr.open_zarr(tmp_path / "out" / STORE_NAME, consolidated=False, chunks=None)
    assert (code, bool(stored.attrs["complete"]), stored.sizes["point"]) == (0, True, 1)
