"""The main job's spine (DESIGN.md §3): one module per step, typed records between them
(`records`), each step's requirements and provisions declared and chained in `steps` (`robotlib
steps` lists every chain, its steps, their records and modules).

`watch` runs the perception chain (`frame_step`, `marker_step`: steps 2-4 in one pass,
`MarkerFinder`, the one vision chain; `stick_figure_step`), `reproduce` the level's chain
(`inverse`, `smooth`, `targets`; at the path and figure levels `goal`, `pen_reach`, `pen_plan`) and
the execution (`execute`, `board`), `measure` the drawing and the metrics (`drawing`, `metrics`);
`job` runs them (`imitate`), `recorded` around a log (`replay`, `record`). `config` is the checked
configuration, `demonstration` the demonstrator's motion and ground truth, `messages` the log/stream
messages, `run_plots` the pictures. Each variant is chosen by name from a registry
(`robotlib.registry`).
"""
