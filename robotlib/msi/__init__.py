"""The MSI toy simulator: mental state inference between two 2-D arms (thesis §2.4.1, §4.4).

After Oztop, Wolpert & Kawato (2005), "Mental state inference using visual control parameters".
Modules, in data-flow order:

- `arm`: the two-joint planar arm and 2-D poses;
- `controller`: the actor's reaching loop (eqs. 2.3–2.6) and its open-loop mental simulation;
- `world`: board, targets and robots (Fig. 4.7), the watcher's view, PNG/GIF rendering;
- `watcher`: the discounted distance D_N and the exhaustive search (Fig. 2.2);
- `sgd_search`: the stochastic gradient search over the board (Fig. 2.3, DESIGN.md §9);
- `experiment`: seeded trials, metrics.json and the plots; the `robotlib msi` command.
"""
