"""`robotlib log info|crop|recover|export`: inspect, crop, recover and export perception
logs (logic in robotlib.log)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from robotlib.commands.shared.options import SubParsers
from robotlib.common.errors import BadInput
from robotlib.log.crop import crop_log, parse_frames, same_file
from robotlib.log.reader import LogInfo, LogReader
from robotlib.log.recover import display_name, recover_log
from robotlib.log.writer import partial_path


def register(subparsers: SubParsers) -> None:
    parser = subparsers.add_parser("log", help="inspect and crop perception logs (MCAP)",
                                   description=__doc__)
    sub = parser.add_subparsers(dest="log_command", metavar="LOG_COMMAND",
                                parser_class=type(parser))
    sub.required = True

    info = sub.add_parser("info", help="topics, counts, duration, frame size, recovery")
    info.add_argument("log", type=Path, metavar="LOG")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.add_argument("--plot", type=Path, metavar="PNG",
                      help="also draw the message timeline per topic, chunks and any cut")
    info.set_defaults(func=_info)

    crop = sub.add_parser("crop", help="write the messages in a time or frame range to OUT",
                          description="Times are seconds from the log start, half-open "
                          "[start, end); frames A:B index the camera topic, B excluded.")
    crop.add_argument("log", type=Path, metavar="LOG")
    crop.add_argument("out", type=Path, metavar="OUT")
    crop.add_argument("--start", type=float, metavar="S", help="seconds from the log start")
    crop.add_argument("--end", type=float, metavar="S", help="seconds from the log start")
    crop.add_argument("--frames", metavar="A:B", help="camera frames A (kept) to B (not kept)")
    crop.add_argument("--auto", action="store_true",
                      help="find the movement automatically: from the first to the last frame "
                           "where the perceived arm turns faster than 8 deg/s, padded by 3 "
                           "frames")
    crop.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    crop.set_defaults(func=_crop)

    recover = sub.add_parser("recover", help="write a clean log of every message LOG still "
                             "holds (a damaged, cut-off or .partial log) to OUT")
    recover.add_argument("log", type=Path, metavar="LOG")
    recover.add_argument("out", type=Path, metavar="OUT")
    recover.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    recover.set_defaults(func=_recover)

    export = sub.add_parser("export", help="write the log for a standard viewer (Foxglove)",
                            description="Write OUT.mcap with Foxglove's well-known schemas: "
                            "the camera, blobs and markers over it, the perceived, true and "
                            "robot stick figures in 3-D, joints as plots, the metrics "
                            "(robotlib/log/foxglove.py). OUT must not exist.")
    export.add_argument("log", type=Path, metavar="LOG")
    export.add_argument("out", type=Path, metavar="OUT.mcap")
    export.add_argument("--foxglove", action="store_true", required=True,
                        help="Foxglove / Lichtblick schemas (the one export format)")
    export.add_argument("--images", choices=("raw", "jpeg", "png"), default="raw",
                        help="camera frames as foxglove.RawImage yuyv (default, lossless) or "
                             "foxglove.CompressedImage")
    export.add_argument("--metrics", type=Path, metavar="JSON",
                        help="the run's metrics.json (default: LOG.metrics.json, or "
                             "metrics.json beside a run's perception.mcap, if there)")
    export.add_argument("--robot", help="the robot whose forward model draws its arm "
                                        "(default: the log's imitation_config, else nao)")
    export.add_argument("--partial", action="store_true",
                        help="export what can be read of a damaged log")
    export.set_defaults(func=_export)


def _summary(info: LogInfo) -> dict[str, object]:
    return {
        "path": str(info.path), "bytes": info.file_bytes, "format_version": info.format_version,
        "library": info.library, "metadata": info.metadata, "messages": info.message_count,
        "chunks": len(info.chunks), "duration_s": info.duration_s,
        "frame_size_px": list(info.frame_size_px) if info.frame_size_px else None,
        "topics": {t.topic: {"count": t.count, "schema": t.schema_name,
                             "first_s": (t.first_ns - (info.start_ns or 0)) / 1e9,
                             "last_s": (t.last_ns - (info.start_ns or 0)) / 1e9}
                   for t in info.topics},
        "recovered": info.recovered,
        "recovery": None if info.recovery is None else info.recovery.to_json(),
    }


def _info(args: argparse.Namespace) -> int:
    with LogReader(args.log) as reader:
        info = reader.info
        if args.plot:
            from robotlib.log.timeline_plot import plot_timeline

            plot_timeline(reader, args.plot)
    if args.json:
        print(json.dumps(_summary(info), indent=2))
        return 0
    size = "-" if info.frame_size_px is None else "x".join(map(str, info.frame_size_px))
    print(f"log        {info.path}  ({info.file_bytes} bytes, format {info.format_version})")
    print(f"written by {info.library}")
    for k, v in sorted(info.metadata.items()):
        print(f"  {k}: {v}")
    print(f"duration   {info.duration_s:.3f} s, {info.message_count} messages in "
          f"{len(info.chunks)} chunks, frames {size} px")
    width = max((len(t.topic) for t in info.topics), default=5)
    for t in info.topics:
        t0 = (t.first_ns - (info.start_ns or 0)) / 1e9
        t1 = (t.last_ns - (info.start_ns or 0)) / 1e9
        print(f"  {t.topic:<{width}}  {t.count:>7}  {t0:8.3f} .. {t1:8.3f} s  {t.schema_name}")
    rec = info.recovery
    print("status     " + ("complete" if rec is None else rec.describe()))
    for x in rec.lost if rec is not None else ():
        print("  lost     " + x.describe(info.start_ns))
    for problem in rec.problems if rec is not None else ():
        print("  damaged  " + problem)
    return 0


def _crop(args: argparse.Namespace) -> int:
    given = [args.frames is not None, args.start is not None or args.end is not None, args.auto]
    if sum(given) > 1:
        raise BadInput("give one of --start/--end, --frames or --auto")
    frames = parse_frames(args.frames) if args.frames is not None else None
    if args.auto:
        from robotlib.log.movement import find_movement

        frames = find_movement(args.log)
        print(f"movement found in frames {frames[0]}:{frames[1]}")
    result = crop_log(args.log, args.out, start_s=args.start, end_s=args.end, frames=frames,
                      overwrite=args.force)
    print(f"wrote {result.path}: {result.n_messages} messages, {result.n_frames} frames, "
          f"{(result.end_ns - result.start_ns) / 1e9:.3f} s")
    return 0


def _recover(args: argparse.Namespace) -> int:
    result = recover_log(args.log, args.out, overwrite=args.force)
    status = "it was complete" if result.recovery is None else result.recovery.describe()
    print(f"wrote {display_name(result.path)}: {result.n_messages} messages; "
          f"{display_name(args.log)}: {status}")
    if same_file(args.log, partial_path(args.out)):
        print(f"{display_name(args.log)} is kept as it was: delete it once "
              f"{display_name(args.out)} is checked (a new recording to that name refuses to "
              "start while it is there)")
    return 0


def _export(args: argparse.Namespace) -> int:
    import time

    from robotlib.log.foxglove import export_foxglove

    t0 = time.perf_counter()
    res = export_foxglove(args.log, args.out, images=args.images, metrics=args.metrics,
                          robot=args.robot, partial=args.partial)
    dt = time.perf_counter() - t0
    print(f"wrote {res.path}: {res.n_out} messages on {len(res.by_topic)} topics from "
          f"{res.n_in}, {res.bytes} bytes, in {dt:.2f} s")
    if res.recovered:
        print(f"the source was damaged: {res.recovered}")
    return 0
