"""Fig. 1 (analysis.report.diagram_figure): boxes and arrows come from the interconnect systems."""

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from indindo.analysis.report import diagram_figure as dg
from indindo.blocks.parameters import CASES, DEFAULT_SETTINGS
from indindo.diagrams import registry
from indindo.diagrams.loops import make_indi_loop, make_loop, make_ndi_ndo_loop

matplotlib.use("Agg")
NOMINAL = CASES["nominal"]


@pytest.fixture(scope="module")
def indi():
    return make_indi_loop(DEFAULT_SETTINGS, NOMINAL)


@pytest.fixture(scope="module")
def ndo():
    return make_ndi_ndo_loop(DEFAULT_SETTINGS, NOMINAL)


def _edge(loop, src, dst):
    return next(e for e in dg.block_edges(loop) if (e.src, e.dst) == (src, dst))


def test_every_nonzero_interconnection_entry_is_a_connection(indi):
    n = np.count_nonzero(indi.connect_map) + np.count_nonzero(indi.input_map)
    assert len(dg.connections(indi)) == n


def test_tracking_feeds_nu_to_indi(indi):
    assert _edge(indi, "tracking", "indi").signals == (("nu", "nu"),)


def test_partial_vector_is_shown_with_its_index_range(indi):
    assert _edge(indi, "plant", "force_filter").signals == (("w_applied[0:3]", "F_applied"),)


def test_unsynchronised_indi_takes_w_f_from_the_plant():
    loop = make_indi_loop(DEFAULT_SETTINGS.with_options(synchronize=False), NOMINAL)
    assert _edge(loop, "plant", "indi").signals == (("R", "R"), ("w_applied", "w_f"))


def test_unsynchronised_indi_has_no_wrench_filters():
    loop = make_indi_loop(DEFAULT_SETTINGS.with_options(synchronize=False), NOMINAL)
    assert {"force_filter", "torque_filter"}.isdisjoint(dg.layout(loop))


def test_ndo_feeds_d_hat_to_ndi(ndo):
    assert _edge(ndo, "ndo", "ndi").signals == (("d_hat", "d_hat"),)


def test_exogenous_noise_enters_the_imu(ndo):
    assert _edge(ndo, dg.EXOGENOUS, "imu").signals == (("n_acc", "n_acc"), ("n_gyro", "n_gyro"))


def test_layout_places_every_block_once(indi):
    pos = dg.layout(indi)
    assert sorted(pos) == sorted(s.name for s in indi.syslist) and \
        len(set(pos.values())) == len(pos)


def test_forward_path_runs_left_to_right(ndo):
    pos = dg.layout(ndo)
    xs = [pos[n][0] for n in ("reference", "tracking", "ndi", "allocation", "plant")]
    assert xs == sorted(xs) and len(set(xs)) == len(xs)


def test_figure_has_one_box_per_block(indi, ndo):
    fig = dg.fig_block_diagrams({"INDI": indi, "NDI+NDO": ndo})
    fig.canvas.draw()
    n_boxes = sum(len(ax.patches) for ax in fig.axes)
    assert n_boxes == len(indi.syslist) + len(ndo.syslist)


def test_figure_names_every_block(ndo):
    fig = dg.fig_block_diagrams({"NDI+NDO": ndo})
    texts = " ".join(t.get_text() for t in fig.axes[0].texts)
    assert all(s.name in texts for s in ndo.syslist)


def test_connection_table_text_is_python_control_output(indi):
    text = dg.connection_table_text(indi)
    assert "signal" in text and "source" in text and "destination" in text


def _table_rows(text):
    return text.splitlines()[3:]  # after the warning and the header


def test_connection_table_keeps_every_row_python_control_prints(indi):
    import io
    import warnings
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with warnings.catch_warnings(), redirect_stdout(buf):
        warnings.simplefilter("ignore")
        indi.connection_table()
    assert sorted(_table_rows(dg.connection_table_text(indi))) == \
        sorted(buf.getvalue().splitlines()[2:])


def test_connection_table_rows_follow_the_block_signals(indi):
    # python-control prints them in set order (changes with PYTHONHASHSEED); ours are in
    # the order the signals first appear in loop.syslist
    labels = [lbl for s in indi.syslist for lbl in (*s.input_labels, *s.output_labels)]
    first = list(dict.fromkeys(labels))
    shown = [row.split("|", 1)[0].strip() for row in _table_rows(dg.connection_table_text(indi))]
    assert shown == [lbl for lbl in first if lbl in shown]


def test_connection_table_marks_python_controls_warning(indi):
    assert dg.connection_table_text(indi).startswith(dg.WARNING_PREFIX)


# ------------------------------------------------------------ every registered law
#: the law blocks of each built-in law: its law block (output w) and, but for INDI, its
#: estimator (output d_hat; a zero source for plain NDI). Filters, differentiators and
#: the shared blocks are not law blocks.
LAW_BLOCKS = {"indi": {"indi"}, "ndi_ndo": {"ndi", "ndo"}, "ndi": {"ndi", "no_observer"},
              "ndi_mbo": {"ndi", "mbo"}, "ndi_eso": {"ndi", "eso"}}


@pytest.mark.parametrize("key", sorted(LAW_BLOCKS))
def test_law_blocks_are_the_laws_wrench_and_estimate_blocks(key):
    loop = make_loop(key, DEFAULT_SETTINGS, NOMINAL)
    assert {s.name for s in loop.syslist if dg.is_law_block(s)} == LAW_BLOCKS[key]


def test_figure_of_five_loops_has_one_box_per_block():
    loops = {registry.get(k).label: make_loop(k, DEFAULT_SETTINGS, NOMINAL)
             for k in ("indi", "ndi_ndo", "ndi", "ndi_mbo", "ndi_eso")}
    fig = dg.fig_block_diagrams(loops)
    fig.canvas.draw()
    assert sum(len(ax.patches) for ax in fig.axes) == sum(len(lp.syslist)
                                                         for lp in loops.values())


def test_law_blocks_are_drawn_red(ndo):
    ax = dg.fig_block_diagrams({"NDI+NDO": ndo}).axes[0]
    red = to_rgba("#fde2e2")
    boxes = [p for p in ax.patches if p.get_facecolor() == red]
    assert len(boxes) == sum(dg.is_law_block(s) for s in ndo.syslist) == 2
