"""What people look at: figures, the report, the Rerun timeline and the interactive explorer.

`plots` (the paper's figures and the crash-test figures), `sweep_plots`, `palette`, `report`
(``results/report.md``), `timeline` (Rerun recordings), `explorer` (the ipywidgets explorer),
`svgframe` and `browser` (the explorer in a headless browser).

Uses the model, the crash tests and the studies; nothing below imports it but `CrashResult.plot`,
which imports `lms.views.plots` when called.
"""
