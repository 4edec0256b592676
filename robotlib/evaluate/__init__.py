"""`robotlib evaluate`: a grid of imitation jobs run on Dask, and their metrics collected
(DESIGN.md §16).

`grid` builds the cells (stable ids); `labels` says which action a recording shows and the
figure it should give; `cells` runs one cell (`run_cell`, one `robotlib.pipeline.job.imitate`,
never raising); `results` writes a cell's files and ``results.csv``; `summary` makes
``summary.json`` and the terminal table; `plots` the error, confusion and accuracy figures;
`progress` the progress line; `runner` runs the grid (`evaluate`), locally or on an existing
cluster, with resume. Only `runner` and `cells` touch Dask, and only when a grid runs.
"""
