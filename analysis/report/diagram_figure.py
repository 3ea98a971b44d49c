"""Fig. 1 drawn from the actual ``ct.interconnect`` systems.

The boxes are ``loop.syslist`` and the arrows are read from the interconnection
matrices (``connect_map`` for block-to-block signals, ``input_map`` for the exogenous
inputs), so the picture cannot drift from the code in ``diagrams.loops``.

Layout: the blocks are layered by the longest path from the sources after removing the
back edges of a depth-first search (the feedback connections). Blocks up to the plant's
layer form the forward path (top row, left to right); the blocks after it form the
feedback path, drawn in a lower row folded back under the forward path (right to left),
as in a hand-drawn block diagram.
"""

from __future__ import annotations

import io
import warnings
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import FancyBboxPatch

from indindo.blocks._lazy import control as ct

__all__ = ["COLUMN_SPACING", "EXOGENOUS", "LAW_SIGNALS", "WARNING_PREFIX", "Connection", "Edge",
           "block_edges", "connection_rows", "connection_table_text", "connections",
           "fig_block_diagrams", "is_law_block", "layout"]

EXOGENOUS = "exogenous"
#: how ``connection_table_text`` marks a warning python-control gave (one line each)
WARNING_PREFIX = "# python-control warning:"
COLUMN_SPACING = 2.8  # box centres [axis units]; boxes are 1.7 wide
#: outputs that make a block a law or its estimator (drawn red): the commanded wrench
#: and the disturbance estimate, as every registered controller names them
LAW_SIGNALS = ("w", "d_hat")


@dataclass(frozen=True)
class Connection:
    """One element-wise connection: ``dst.dst_signal`` is fed by ``src.src_signal``.

    ``src`` is ``"exogenous"`` for a loop input (then ``src_signal`` is the loop input's
    name).
    """

    src: str
    src_signal: str
    dst: str
    dst_signal: str
    gain: float = 1.0


def connections(loop: ct.InterconnectedSystem) -> list[Connection]:
    """Every non-zero entry of the loop's ``connect_map`` and ``input_map``."""
    out: list[Connection] = []
    in_owner, out_owner = [], []
    for sys in loop.syslist:
        in_owner += [(sys.name, label) for label in sys.input_labels]
        out_owner += [(sys.name, label) for label in sys.output_labels]
    cmap = np.asarray(loop.connect_map)
    for i, j in zip(*np.nonzero(cmap)):
        (dst, dsig), (src, ssig) = in_owner[i], out_owner[j]
        out.append(Connection(src, ssig, dst, dsig, float(cmap[i, j])))
    imap = np.asarray(loop.input_map)
    for i, j in zip(*np.nonzero(imap)):
        dst, dsig = in_owner[i]
        out.append(Connection(EXOGENOUS, loop.input_labels[j], dst, dsig, float(imap[i, j])))
    return out


def _base(label: str) -> str:
    return label.split("[", 1)[0]


def _index(label: str) -> int:
    return int(label.split("[", 1)[1].rstrip("]")) if "[" in label else 0


def _compress(indices: list[int]) -> str:
    """[0, 1, 2] -> ``"0:3"``; [3, 5] -> ``"3,5"``."""
    idx = sorted(set(indices))
    if idx == list(range(idx[0], idx[-1] + 1)) and len(idx) > 1:
        return f"{idx[0]}:{idx[-1] + 1}"
    return ",".join(str(i) for i in idx)


@dataclass(frozen=True)
class Edge:
    """A block-level arrow: vector signals from ``src`` to ``dst`` (e.g. ``nu -> nu``)."""

    src: str
    dst: str
    signals: tuple[tuple[str, str], ...]  # (source signal, destination signal), vectorised

    @property
    def label(self) -> str:
        names = []
        for s, d in self.signals:
            names.append(s if _base(s) == _base(d) or self.src == EXOGENOUS else f"{s}\u2192{d}")
        names = list(dict.fromkeys(names))
        # three signals a line keeps labels inside the gap between two boxes
        return "\n".join(", ".join(names[i:i + 3]) for i in range(0, len(names), 3))


def block_edges(loop: ct.InterconnectedSystem) -> list[Edge]:
    """Connections grouped by (source block, destination block) and vector signal.

    Element indices are compressed: ``plant.w_applied[0..2] -> force_filter.F_applied``
    becomes the signal pair ``("w_applied[0:3]", "F_applied")``; a full vector keeps its
    base name only.
    """
    sizes_out = {(s.name, _base(lbl)): 0 for s in loop.syslist for lbl in s.output_labels}
    for s in loop.syslist:
        for lbl in s.output_labels:
            sizes_out[(s.name, _base(lbl))] += 1
    sizes_in = {}
    for lbl in loop.input_labels:
        sizes_in[_base(lbl)] = sizes_in.get(_base(lbl), 0) + 1
    groups: dict[tuple[str, str], dict[tuple[str, str], list[int]]] = {}
    for c in connections(loop):
        key = (_base(c.src_signal), _base(c.dst_signal))
        groups.setdefault((c.src, c.dst), {}).setdefault(key, []).append(_index(c.src_signal))
    edges = []
    for (src, dst), sigs in groups.items():
        pairs = []
        for (s, d), idx in sigs.items():
            full = sizes_in.get(s) if src == EXOGENOUS else sizes_out.get((src, s))
            pairs.append((s if len(set(idx)) == full else f"{s}[{_compress(idx)}]", d))
        edges.append(Edge(src, dst, tuple(pairs)))
    return edges


def connection_rows(loop: ct.InterconnectedSystem) -> list[tuple[str, str, str]]:
    """(source, destination, signals) per block-level edge, in ``loop.syslist`` order."""
    order = {EXOGENOUS: -1} | {s.name: i for i, s in enumerate(loop.syslist)}
    edges = sorted(block_edges(loop), key=lambda e: (order[e.dst], order[e.src]))
    return [(e.src, e.dst, ", ".join(f"{s} -> {d}" for s, d in e.signals)) for e in edges]


def connection_table_text(loop: ct.InterconnectedSystem) -> str:
    """The output of ``ct.connection_table(loop)`` as text (its warning included).

    python-control builds that table from signal names; for the explicitly connected
    loops here it warns that it is incomplete, which is why ``connection_rows`` reads
    the interconnection matrices instead. It prints one row per signal in the order of a
    ``set`` of names, which changes with ``PYTHONHASHSEED``; the rows are put in the
    order the signals first appear in ``loop.syslist`` (inputs, then outputs of each
    block), so the text is the same on every run.
    """
    buf, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, redirect_stdout(buf), \
            redirect_stderr(err):
        warnings.simplefilter("always")
        ct.connection_table(loop)
    notes = "".join(f"{WARNING_PREFIX} {w.message}\n" for w in caught)
    header, rows = buf.getvalue().splitlines()[:2], buf.getvalue().splitlines()[2:]
    labels = [lbl for s in loop.syslist for lbl in (*s.input_labels, *s.output_labels)]
    order = {lbl: i for i, lbl in enumerate(dict.fromkeys(labels))}
    rows.sort(key=lambda row: order.get(row.split("|", 1)[0].strip(), len(order)))
    return notes + "".join(line + "\n" for line in header + rows)


# ------------------------------------------------------------------ layout
def layout(loop: ct.InterconnectedSystem) -> dict[str, tuple[float, float]]:
    """Box centres ``(x, y)`` of every block, computed from the connection graph."""
    names = [s.name for s in loop.syslist]
    succ: dict[str, list[str]] = {n: [] for n in names}
    for e in block_edges(loop):
        if e.src != EXOGENOUS and e.dst not in succ[e.src]:
            succ[e.src].append(e.dst)
    has_input = {e.dst for e in block_edges(loop) if e.src != EXOGENOUS}
    roots = [n for n in names if n not in has_input] or names[:1]
    # depth-first search from the sources: edges to a block on the stack are feedback
    state: dict[str, int] = {}
    forward: dict[str, list[str]] = {n: [] for n in names}

    def visit(n: str) -> None:
        state[n] = 1
        for m in succ[n]:
            if state.get(m) == 1:
                continue  # back edge
            forward[n].append(m)
            if m not in state:
                visit(m)
        state[n] = 2

    for r in roots + names:
        if r not in state:
            visit(r)
    layer = {n: 0 for n in names}
    for _ in names:  # longest path in the acyclic forward graph
        for n in names:
            for m in forward[n]:
                layer[m] = max(layer[m], layer[n] + 1)
    fold = layer.get("plant", max(layer.values()))
    slots: dict[tuple[int, int], list[str]] = {}
    for n in names:
        row, col = (0, layer[n]) if layer[n] <= fold else (1, 2 * fold - layer[n] + 1)
        slots.setdefault((row, col), []).append(n)
    pos = {}
    for (row, col), members in slots.items():
        for j, n in enumerate(members):
            # forward-path blocks sharing a layer stack upwards, feedback blocks downwards
            pos[n] = (COLUMN_SPACING * col, 1.0 * j if row == 0 else -1.8 - 1.0 * j)
    return pos


def _signal_names(labels) -> set[str]:
    """``["w[0]", ..., "d_hat[5]"]`` -> ``{"w", "d_hat"}``."""
    return {label.split("[", 1)[0] for label in labels}


def is_law_block(sys: ct.NonlinearIOSystem) -> bool:
    """Whether a block is a control law or its estimator: it outputs the commanded
    wrench or a disturbance estimate (``LAW_SIGNALS``), whatever the controller."""
    return bool(_signal_names(sys.output_labels) & set(LAW_SIGNALS))


def _block_text(sys: ct.NonlinearIOSystem) -> str:
    return f"{sys.name}\n{sys.ninputs} in / {sys.noutputs} out / {sys.nstates} st"


def _draw(ax, loop: ct.InterconnectedSystem, title: str) -> None:
    pos = layout(loop)
    boxes = {}
    for sys in loop.syslist:
        x, y = pos[sys.name]
        face = "#fde2e2" if is_law_block(sys) else \
            "#e2ecfd" if sys.name == "plant" else "#f2f2f2"
        box = FancyBboxPatch((x - 0.85, y - 0.3), 1.7, 0.6, boxstyle="round,pad=0.04",
                             fc=face, ec="black", lw=0.8)
        ax.add_patch(box)
        ax.text(x, y, _block_text(sys), ha="center", va="center", fontsize=6.2)
        boxes[sys.name] = box
    edges = block_edges(loop)
    ext: dict[str, list[str]] = {}
    for e in edges:
        if e.src == EXOGENOUS:
            ext.setdefault(e.dst, []).append(e.label)
            continue
        (x0, y0), (x1, y1) = pos[e.src], pos[e.dst]
        back = x1 < x0 or (x1 == x0 and y1 > y0)
        if abs(x1 - x0) < 1e-9 and abs(y1 - y0) > 1.5:
            rad = 0.5  # a vertical arrow past a box in between bends round it
        else:
            rad = 0.25 if back else (0.0 if abs(y1 - y0) < 1e-9 else 0.1)
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                    arrowprops=dict(arrowstyle="-|>", lw=0.7, color="dimgray",
                                    patchA=boxes[e.src], patchB=boxes[e.dst],
                                    shrinkA=1, shrinkB=1, connectionstyle=f"arc3,rad={rad}"))
        # the label sits at the curve's midpoint (offset of an arc3 curve)
        mx, my = (x0 + x1) / 2, (y0 + y1) / 2
        dx, dy = x1 - x0, y1 - y0
        mx, my = mx + rad * dy * 0.5, my - rad * dx * 0.5
        ax.text(mx, my, e.label, fontsize=4.8, ha="center", va="center", color="navy",
                bbox=dict(fc="white", ec="none", alpha=0.75, pad=0.3))
    top = max(p[1] for p in pos.values())
    for dst, labels in ext.items():
        x, y = pos[dst]
        text = ", ".join(labels)
        if y >= top - 1e-9:  # top row: from above
            ax.annotate("", xy=(x, y + 0.34), xytext=(x, y + 0.8),
                        arrowprops=dict(arrowstyle="-|>", lw=0.7, color="darkgreen"))
            ax.text(x, y + 0.86, text, fontsize=5.2, ha="center", va="bottom",
                    color="darkgreen")
        else:  # lower rows: from the right, clear of the arrows from above
            ax.annotate("", xy=(x + 0.9, y), xytext=(x + 1.5, y),
                        arrowprops=dict(arrowstyle="-|>", lw=0.7, color="darkgreen"))
            ax.text(x + 1.55, y, text.replace(", ", "\n"), fontsize=5.2, ha="left",
                    va="center", color="darkgreen")
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    ax.set_xlim(min(xs) - 1.2, max(xs) + 2.2)
    ax.set_ylim(min(ys) - 0.9, max(ys) + 1.3)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=9)


def fig_block_diagrams(loops: dict[str, ct.InterconnectedSystem]) -> Figure:
    """Fig. 1: one panel per loop, boxes = ``loop.syslist``, arrows = its connections.

    Each box shows the block's name and its numbers of inputs, outputs and states;
    an arrow carries the vector signals it connects (``src -> dst`` when the names
    differ); green arrows are the loop's exogenous inputs (wind, external wrench,
    IMU noise).
    """
    fig = Figure(figsize=(12, 4.2 * len(loops)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(loops), 1))
    for ax, (title, loop) in zip(axes, loops.items()):
        _draw(ax, loop, f"{title}: {loop.name} ({len(loop.syslist)} blocks, "
                        f"{loop.nstates} states)")
    return fig
