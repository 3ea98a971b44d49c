"""The three studies' report sections: every number and verdict of the text from the result."""

from __future__ import annotations


import numpy as np
import xarray as xr

from indindo.analysis.claims import VERDICT_CODES
from indindo.analysis.report.studies import (MISMATCH_FLOOR, base_agreement,
                                             base_agreement_sentence, claim_sentence,
                                             verdict_factors, verdict_markdown,
                                             write_mismatch_section)
from indindo.analysis.studies.designs import (INERTIA, MASS, MismatchSize, mismatch_sweep_text,
                                              preset)
from indindo.analysis.studies.reductions import (EFFECT_VAR, T_VAR, VERDICT_VAR, mismatch_maps,
                                                 verdict_table)
from indindo.analysis.studies.run import StudyResult
from indindo.analysis.studies.sweep_file import design_points, parse_sweep


METRICS = ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss", "energy", "rms_dw_vs_indi", "diverged")


def _dataset(values: dict[str, np.ndarray], coords: dict[str, np.ndarray], cases, controllers,
             n_rep: int) -> xr.Dataset:
    """A sweep-shaped Dataset: every metric (point, case, controller, rep)."""
    n_p = len(next(iter(coords.values())))
    shape = (n_p, len(cases), len(controllers), n_rep)
    data = {m: (("point", "case", "controller", "rep"),
                np.asarray(values.get(m, np.ones(shape)), dtype=float)) for m in METRICS}
    c = {"point": np.arange(n_p), "case": np.array(cases, dtype=object),
         "controller": np.array(controllers, dtype=object), "rep": np.arange(n_rep)}
    c.update({k: ("point", np.asarray(v)) for k, v in coords.items()})
    return xr.Dataset(data, coords=c)


def _verdict_ds(codes: np.ndarray, effects: np.ndarray) -> xr.Dataset:
    claims = [f"claim_{i}" for i in range(codes.shape[1])]
    return xr.Dataset({VERDICT_VAR: (("point", "claim"), codes),
                       EFFECT_VAR: (("point", "claim"), effects),
                       T_VAR: (("point", "claim"), np.zeros(codes.shape))},
                      coords={"point": np.arange(codes.shape[0]),
                              "claim": np.array(claims, dtype=object)})


def test_verdict_table_markdown_from_known_verdicts():
    h, f = VERDICT_CODES["holds"], VERDICT_CODES["reversed"]
    ds = _verdict_ds(np.array([[h], [f]], dtype=np.int8), np.array([[0.12], [-0.3]]))
    md = verdict_markdown(verdict_table(ds, ["base", "x=on"]))
    assert md.splitlines()[2] == "| `claim_0` | ✔ +12% | ⇄ -30% |"


def test_claim_sentence_names_where_the_verdict_flips():
    h, n = VERDICT_CODES["holds"], VERDICT_CODES["holds but negligible"]
    ds = _verdict_ds(np.array([[h], [n], [h]], dtype=np.int8), np.array([[0.2], [0.01], [0.3]]))
    text = claim_sentence(verdict_table(ds, ["base", "a=1", "b=2"]), "claim_0")
    assert text == ("- `claim_0`: holds at the base; negligible at a=1; 1 of 2 points "
                    "change it.")


# ------------------------------------------------------------------ study 3
def _mismatch_ds(shift: float) -> xr.Dataset:
    """NDI+NDO's metrics 1, INDI's 1 + dm - shift: the relative difference is dm - shift."""
    size = MismatchSize(n=5)
    pts = design_points(parse_sweep(mismatch_sweep_text(size)))
    dm = np.array([p[MASS] for p in pts])
    dj = np.array([p[INERTIA] for p in pts])
    v = {m: np.ones((len(pts), 1, 2, 1)) for m in METRICS}
    for m in ("rms_p", "rms_R", "rms_p_ss", "rms_R_ss"):
        v[m][:, 0, 0, 0] = 1.0 + dm - shift
    return _dataset(v, {MASS: dm, INERTIA: dj}, ["nominal"], ["indi", "ndi_ndo"], 1)


def test_mismatch_section_states_the_computed_sign_change(tmp_path):
    ds = _mismatch_ds(0.1)
    maps = mismatch_maps(ds, "nominal")
    result = StudyResult("mismatch", MismatchSize(n=5), ds.assign(
        n_realisations=(("point", "case"), np.ones((ds.sizes["point"], 1), int))),
        [], maps, 1.0, {})
    text = "\n".join(write_mismatch_section(result, tmp_path))
    assert "along the mass axis (dJ = 0): +10.0 %" in text


def test_the_verdict_section_names_only_the_factors_swept():
    assert verdict_factors(preset("verdicts", "quick")) == [
        "the observer bandwidth (times 2 of its default)", "the centre of pressure r_cp (times 0)"]


def test_mismatch_differences_below_the_floor_count_as_no_effect(tmp_path):
    ds = _mismatch_ds(0.1)
    # RMS_R at rounding level on both sides, as without wind: no effect
    ds["rms_R_ss"] = ds["rms_R_ss"] * 0 + 1e-14
    ds["rms_R_ss"].loc[{"controller": "indi"}] = 1e-14 + 1e-16 * ds[MASS]
    maps = mismatch_maps(ds, "nominal")
    result = StudyResult("mismatch", MismatchSize(n=5), ds.assign(
        n_realisations=(("point", "case"), np.ones((ds.sizes["point"], 1), int))),
        [], maps, 1.0, {})
    text = "\n".join(write_mismatch_section(result, tmp_path))
    assert "RMS_R" in text and "no effect above rounding on this grid" in text
    assert MISMATCH_FLOOR == 1e-10


def _claims(**verdicts):
    from indindo.analysis.claims import ClaimResult
    return [ClaimResult(k, "", "", v, "") for k, v in verdicts.items()]


def test_base_agreement_counts_the_claims_the_base_point_reproduces():
    h, f = VERDICT_CODES["holds"], VERDICT_CODES["reversed"]
    table = verdict_table(_verdict_ds(np.array([[h, f]], dtype=np.int8), np.zeros((1, 2))),
                          ["base"])
    agree, n, differ = base_agreement(table, _claims(claim_0="holds", claim_1="holds"))
    assert (agree, n, len(differ)) == (1, 2, 1)


def test_base_agreement_sentence_names_a_claim_that_differs():
    h, f = VERDICT_CODES["holds"], VERDICT_CODES["reversed"]
    table = verdict_table(_verdict_ds(np.array([[h, f]], dtype=np.int8), np.zeros((1, 2))),
                          ["base"])
    text = base_agreement_sentence(table, _claims(claim_0="holds", claim_1="holds"), 3,
                                   "20 realisations")
    assert "on 1 of 2 claims" in text and "`claim_1` (reversed at the base point" in text


# ------------------------------------------------------------------ study 4
def _interaction_maps(ratio: np.ndarray):
    from indindo.analysis.studies.designs import DEFAULT_BANDWIDTH_FACTOR
    from indindo.analysis.studies.reductions import InteractionMaps

    k = np.array([DEFAULT_BANDWIDTH_FACTOR, 0.5, 1.0])
    cp = np.array([0.0, 1.0, 2.0])
    return InteractionMaps(k, cp, ("light_model",), ("ndi_ndo",), "indi", "rms_R_ss",
                           {("light_model", "ndi_ndo"): ratio},
                           {"light_model": np.ones((3, 3))})


def test_interaction_sentence_reads_a_product_gap():
    from indindo.analysis.report.studies import _interaction_sentence

    # log ratio = r_cp scale x ln(1/k): nothing at r_cp = 0, a product elsewhere
    k, cp = np.array([1 / (2 * np.pi), 0.5, 1.0]), np.array([0.0, 1.0, 2.0])
    text = _interaction_sentence(_interaction_maps(np.exp(np.outer(cp, -np.log(k)))),
                                 "light_model", "ndi_ndo")
    assert "no gap" in text and "the gap is the product of the two factors" in text


def test_interaction_sentence_follows_a_gap_at_zero_r_cp():
    from indindo.analysis.report.studies import _interaction_sentence

    # log ratio = 1 + r_cp scale + k: a gap at r_cp = 0, a sum of the two terms
    ratio = np.exp(1.0 + np.add.outer([0.0, 1.0, 2.0], [0.16, 0.5, 1.0]))
    text = _interaction_sentence(_interaction_maps(ratio), "light_model", "ndi_ndo")
    assert "a gap remains" in text and "not the product of the two factors alone" in text


def test_mismatch_linear_lines_name_the_outer_root_and_the_inner_radius(tmp_path):
    from indindo.analysis.report.studies import _linear_lines

    v = np.array([-0.5, 0.0, 0.5])
    z_slow = 0.999977
    linear = {"rho": {"indi": np.full((3, 3), z_slow)},
              "rho_inner": {"indi": 0.98 + 0.01 * np.add.outer(v, v)},
              "boundary": {"indi": {}}, "outer_slowest": (-0.232, z_slow)}
    (line,) = _linear_lines(linear, v, v)
    assert "outer attitude loop's slowest root" in line and "which no mismatch moves" in line
    assert "goes from 0.970000 to 0.990000 (largest at dm = +50 %, dJ = +50 %)" in line
