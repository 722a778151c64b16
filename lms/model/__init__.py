"""The model: a car's front structure as masses joined by nonlinear members, and its crash.

`design` (masses, members, topology), `dataset` (the CSV tables under ``data/``), `tuning` (energy
indices to forces and stiffnesses), `options` (the readings of the laws and the step), `layout`
(the member table's columns), `laws` (each member law, written once), `kernel` and `lanes` (the
compiled integrators: one design, and many side by side), `tables` (designs to the integrators'
arrays), `simulate` (the entry points) and `result` (what a run returns).

Nothing here imports the crash tests, the studies or the views, but for one call: `CrashResult.plot`
asks `lms.views.plots` to draw the result, importing it when called (the layers contract's one
named exception, pyproject.toml).
"""
