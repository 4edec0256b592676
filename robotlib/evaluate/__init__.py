"""`robotlib evaluate`: a grid of imitation jobs run on Dask, and their metrics collected
(DESIGN.md §16).

- `grid`: the grid (recorded motions or scripted figures x level x perception x robot x inverse
  x backend x seed) as `Cell`s with stable ids;
- `labels`: which action a recorded motion shows (a UTD-style name ``aN_sM_tK`` or a labels
  CSV), the figure it should give (`robotlib.gesture.actions`), and the figure a run recognised;
- `cells`: `run_cell`, one cell = one `robotlib.pipeline.job.imitate` run in the calling
  process (a Dask worker), never raising;
- `results`: a cell's files written atomically under ``cells/<id>/``; the rows of
  ``results.csv``;
- `summary`: ``summary.json`` (per group of parameters: counts, means, medians, p90,
  recognition accuracy and confusion tables, every headline over all the cells: a failed or
  inkless cell is not recognised and the worst shape error) and the terminal table;
- `plots`: error distributions, confusion tables, accuracy per action;
- `progress`: the progress line (cells done, failed, rate, time left);
- `runner`: `evaluate`, on a local Dask cluster or an existing one; resume; tries counted.

Only `runner` and `cells` touch Dask, and only when a grid runs.
"""
