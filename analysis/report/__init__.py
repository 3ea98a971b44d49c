"""The report: its orchestration, sections, figures, context, and the analyses' prose.

- ``build``: ``build_report`` runs the campaigns, the ablations, the studies and the
  analyses once and calls the section writers (``WRITERS``) in report order;
- ``context``: what every writer shares (``ReportContext``, ``SectionOutput``);
- one module per section: ``setup``, ``paper``, ``claims``, ``vehicle``, ``ablations``,
  ``laws``, ``studies``, ``analyses`` (the analyses' sections), ``files``;
- the figures: ``figures`` (paper Figs. 2-7 and the time histories), ``diagram_figure``
  (Fig. 1 from the python-control loops), ``study_figures``;
- the analyses' prose and figures: ``equivalence`` (``analysis.symbolic``), ``frequency``
  and ``frequency_figures`` (``analysis.frequency``), ``linear`` and ``linear_figures``
  (``analysis.linear``).

How numbers are printed is decided in ``analysis.format``. Figure modules import
matplotlib; the others import them when they draw.
"""
