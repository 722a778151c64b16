"""Studies of designs: the paper's claims, the variant study, searches, sweeps and sensitivity.

`claims` (the paper's claims checked one by one), `study` (the reading variants and the zone-4
finding), `search` (energy indices by differential evolution), the sweep in four parts: `space`
(design spaces and their files), `evaluation` (running their samples), `store` (Parquet parts,
resumable) and `pareto` (fronts and rankings), and `sensitivity` (which inputs matter).

Uses the model; never the crash tests or the views.
"""
