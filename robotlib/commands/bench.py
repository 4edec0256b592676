"""`robotlib bench [vision|logs|inverse|evaluate|naoqi|all] [--json FILE]`: speed and accuracy,
measured on this machine (what `make bench` runs). Nothing here asserts a time: it reports."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from robotlib.commands.shared.options import SubParsers, seed


def register(sub: SubParsers) -> None:
    p = sub.add_parser("bench", help="measure speed and accuracy", description=__doc__)
    p.add_argument("what", nargs="?",
                   choices=("vision", "logs", "inverse", "evaluate", "naoqi", "all"),
                   default="all", help="naoqi: against the simulated Nao (not part of all)")
    p.add_argument("--seconds", type=float, default=8.0,
                   help="naoqi: the robot's seconds watched at each camera rate (default 8)")
    p.add_argument("--json", type=Path, help="write the results to this JSON file")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--repeat", type=int, default=1, metavar="N",
                   help="evaluate: measure each worker count N times (default 1)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.models import load_colour_table

    table = load_colour_table()
    results: dict[str, Any] = {}
    if args.what in ("vision", "all"):
        from robotlib.bench.vision import run_vision_bench

        v = run_vision_bench(table, seed=args.seed)
        results = v if args.what == "vision" else {"vision": v}
        print(vision_summary(v))
    if args.what in ("logs", "all"):
        from robotlib.bench.vision import run_log_bench

        lg = run_log_bench(table, seed=args.seed)
        results["logs"] = lg
        print(f"logs: read {lg['read_fps']:.0f} frames/s; read and perceive "
              f"{lg['read_and_perceive_fps']:.0f} frames/s")
    if args.what in ("inverse", "all"):
        from robotlib.inverse import nets_file
        from robotlib.inverse.evaluation import compare_inverse_models, evaluate_figures
        from robotlib.models import inverse_model_path

        inv = {}
        for robot in ("nao-v32", "nao-v5"):
            models = nets_file.load(inverse_model_path(robot, "right"))
            inv[robot] = compare_inverse_models(models)
            inv[robot]["figures"] = evaluate_figures(models)
        results["inverse"] = inv
        print("inverse: " + "; ".join(f"{r}: {json.dumps(_brief(c))}" for r, c in inv.items()))
    if args.what in ("evaluate", "all"):
        from robotlib.bench.evaluate import run_evaluate_bench

        ev = run_evaluate_bench(repeat=max(1, args.repeat))
        results["evaluate"] = ev
        rates = ", ".join(f"{n} worker{'s' if n != '1' else ''} {r:.2f}"
                          for n, r in ev["cells_per_min"].items())
        loads = sorted({x for rs in ev["runs"].values() for r in rs
                        for x in (r["load_before"][0], r["load_after"][0])})
        print(f"evaluate: {ev['grid']['cells']} cells ({ev['grid']['perception']}, "
              f"{ev['grid']['backend']}); cells/min {rates}; ratio "
              f"{ev.get('ratio_2_to_1', float('nan')):.2f} (goal >= 1.7 on 2 cores); "
              f"load average {loads[0]:.1f}..{loads[-1]:.1f} on {ev['cores']} cores; plain "
              f"processes, no Dask: {max(ev['machine_parallelism']):.2f}x with 2")
    if args.what == "naoqi":
        from robotlib.bench.naoqi import run_naoqi_bench

        if not 1.0 <= args.seconds <= 120.0:
            from robotlib.common.errors import BadInput

            raise BadInput(f"--seconds must be in [1, 120], got {args.seconds:g}")
        nq = run_naoqi_bench(table, seconds=args.seconds)
        results = nq
        for r in nq["rates"]:
            age = r["frame_age_ms"] or {"median": float("nan"), "p95": float("nan")}
            rt = r["get_angles_ms"] or {"median": float("nan"), "p95": float("nan")}
            print(f"naoqi {r['fps']} fps: {r['frames_received']} frames received, "
                  f"{r['frames_lost']} lost of {r['frames']}; frame age when perceived "
                  f"median {age['median']:.0f} ms, p95 {age['p95']:.0f} ms; the simulated "
                  f"robot's clock {r['robot_clock_per_wall_s'] or float('nan'):.2f} s per "
                  f"wall-clock s; getAngles round trip median {rt['median']:.2f} ms, p95 "
                  f"{rt['p95']:.2f} ms")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2, default=float))
        print(f"wrote {args.json}")
    return 0


def _brief(c: dict) -> dict:
    """RMS joint error (deg, all joints) of the nets, MLPRegressor and the closed form, and the
    two training times, on the held-out configurations."""
    out = {}
    for k in ("nets", "mlpregressor", "closed_form"):
        if k in c:
            out[f"{k}_rms_deg"] = round(c[k]["rms_joint_error_deg"]["all"], 4)
    out["lm_train_s"] = c.get("lm", {}).get("train_time_s")
    out["mlpregressor_train_s"] = c.get("mlpregressor", {}).get("train_time_s")
    return out


def vision_summary(v: dict) -> str:
    """The vision benchmark's figures, a few lines."""
    ms = v["ms_per_frame"]

    def f(x: float | None, d: int = 3) -> str:
        return "-" if x is None else f"{x:.{d}f}"

    tr = v["tracking"]
    lines = [
        f"vision: {v['frames']} frames x {v['repeats']} passes (load average "
        f"{v['machine']['load_avg'][0]:.2f} on {v['machine']['cpus']} cpus)",
        f"  ms/frame pipeline median {f(ms['pipeline'])}, p95 {f(ms['pipeline_p95'])}, cold "
        f"{f(ms['cold'])}, tracked {f(ms['tracked'])}, whole frame {f(ms['full_frame'])}",
        f"  ms/frame tight baseline median {f(ms['baseline'])}, p95 {f(ms['baseline_p95'])}; "
        f"pipeline/baseline median {v['ratio']:.2f}, p95 {v['ratio_p95']:.2f}",
        f"  ms/frame old baseline (per-window conversions, per-blob Python) median "
        f"{f(ms['old_baseline']['median'])}, p95 {f(ms['old_baseline']['p95'])} (pipeline/old "
        f"median {v['ratio_old_baseline']:.2f})",
        "  median ms/frame of the markers (every step before the stick figure) and the stick "
        "figure: " + "; ".join(f"{who} {s['markers']:.3f} + {s['stick_figure']:.3f}"
                               for who, s in ms["split"].items()),
        "  stages (mean ms, share): " + ", ".join(
            f"{k} {s['mean']:.3f} {100 * s['share']:.0f}%" for k, s in ms["stages"].items()),
        f"  each frame's fastest pass: pipeline median {f(ms['undisturbed']['pipeline']['median'])}"
        f", p95 {f(ms['undisturbed']['pipeline']['p95'])}; baseline median "
        f"{f(ms['undisturbed']['baseline']['median'])}, p95 "
        f"{f(ms['undisturbed']['baseline']['p95'])}",
        f"  caches flushed between frames (as a renderer on this core would): median "
        f"{f(ms['flushed']['median'])}, p95 {f(ms['flushed']['p95'])}",
        f"  in the job: mean {f(ms['in_loop'])} ms/frame (metrics.json timing), here "
        f"{f(ms['job_mean'])} (flushed {f(ms['job_mean_flushed'])}); median after "
        f"registration {f(ms.get('in_loop_median'))}, here {f(ms.get('job_median'))}",
        f"  tracking: {tr['tracked']}/{tr['frames']} frames tracked, {tr['lost']} lost, whole "
        f"frames {tr['full_frame']}",
    ]
    for case, r in (v.get("tracking_robustness") or {}).items():
        hidden = (f"; hidden {r['hidden'][0]}-{r['hidden'][1]}, tracked again at "
                  f"{r['tracked_again']}" if "hidden" in r else "")
        lines.append(f"  tracking, {case}: {r['tracked']}/{r['frames']} tracked, {r['lost']} "
                     f"lost {r['full_frame']}, wrong markers {r['wrong_markers']}{hidden}")
    for who, acc in (("pipeline", v), ("tight baseline", v["baseline_accuracy"]),
                     ("old baseline", v["old_baseline_accuracy"])):
        c = acc["blob_centre_error_px"]
        lines.append(f"  {who}: blob centre error median {f(c['median'])} px, p95 "
                     f"{f(c['p95'])} px; " + ", ".join(
                         f"{n} P {s['precision']:.4f} R {s['recall']:.4f}"
                         for n, s in acc["colour"].items()))
        for method, s in acc["stick_error_deg"].items():
            lines.append(f"    stick error, {method}: upper {f(s['upper'], 2)} deg, lower "
                         f"{f(s['lower'], 2)} deg ({s['frames']} frames)")
    return "\n".join(lines)
