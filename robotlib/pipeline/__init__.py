"""The main job's spine: one module per step of DESIGN.md §3, typed records between them.

| step | what | module |
|---|---|---|
| 1 | the robot's camera frames (or a log's) | `frame` |
| 2-4 | frame -> class image -> blobs -> markers, one compiled pass (`MarkerFinder`) | `markers` |
| 5 | markers -> stick figure (`SOURCES`: perspective, thesis, oracle) | `stick_figure` |
| 6 | stick figure -> joints (nets, closed form) | `inverse` |
| 7 | moving average | `smooth` |
| 8 | equally spaced targets | `targets` |
| 6-8 (path, figure levels) | hand path -> drawing part -> figure -> board strokes | `goal` |
| | where the pen reaches on the board, and the joints that put it there | `pen_reach` |
| | strokes -> pen down, trace, up -> joint targets | `pen_plan` |
| 9 | the controller drives a backend through them (the joints level's board: `board`) | `execute` |
| 10 | the drawing, compared | `drawing` |
| 11 | metrics.json | `metrics` |

`job` runs them in order (`imitate`, `replay`, `record`); `records` holds the records passed
between steps, `config` the checked configuration, `demonstration` the demonstrator's motion
and ground truth, `messages` the log/stream messages, `plots` the pictures. Each variant is
chosen by name from a registry (`robotlib.registry.Registry`).
"""
