"""The `station` command: thin front ends over station's library.

    station plugins [--json]
    station render (LOG | RESULT_DIR) --plugin NAME [--option K=V ...] [--at T | --every N]
                   --out DIR [--video]
    station serve (LOG [--at T] | --listen PORT) [--port HTTP_PORT] [--plugin NAME ...]
                 [--bind ADDR]
    station label IMAGE --seed X,Y,CLASS [--seed ...] --out MASK.png [--classes FILE]

Bad input (a missing file, not a log, an unknown plugin, a bad seed) exits with code 2 and a
one-line message. Every socket binds to 127.0.0.1 unless ``--bind`` says otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robotlib.cli import OneLineParser, escape_unencodable_output, run_reporting
from robotlib.common.errors import BadInput
from robotlib.log import topics

DEFAULT_SERVE_PLUGINS = ("raw", "vision", "stick", "imitation", "drawing")


def _port(text: str) -> int:
    """A TCP port 0..65535 (0: any free one)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a port is an integer 0..65535, got {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is an integer 0..65535, got {value}")
    return value


def _size(text: str) -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    if not sep or not w.isdigit() or not h.isdigit():
        raise BadInput(f"--size is WxH, e.g. 320x240, got {text!r}")
    return int(w), int(h)


def cmd_plugins(args: argparse.Namespace) -> int:
    from station.plugins import discover

    infos = discover()
    if args.json:
        print(json.dumps([i.__dict__ for i in infos], indent=1, default=list))
        return 0
    for i in infos:
        kind = "built-in" if i.builtin else "plugin"
        if i.error:
            print(f"{i.name:12s} BROKEN   {i.value}: {i.error}")
        elif i.result_file:
            print(f"{i.name:12s} {kind:9s}{i.title}  [{i.result_file} of `{i.produced_by}`]")
        else:
            print(f"{i.name:12s} {kind:9s}{i.title}  [{', '.join(i.topics)}]")
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    from station.plugins import parse_options
    from station.render import render

    res = render(args.log, args.plugin, args.out, parse_options(args.option), args.at,
                 args.every, args.video, args.fps, force=args.force)
    for p in res.paths:
        print(p)
    print(f"{res.n_views} view(s) from {res.n_messages} messages or samples", file=sys.stderr)
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from station.labeler import load_classes, read_image
    from station.plugins import PluginHost, parse_options
    from station.server import Station, make_server, serve
    from station.sources import LiveSource, LogSource, Player

    if (args.log is None) == (args.listen is None):
        raise BadInput("give a LOG to replay or --listen PORT, not both or neither")
    if args.at is not None and args.log is None:
        raise BadInput("--at needs a LOG: a live stream cannot seek")
    host = PluginHost.create(args.plugin or list(DEFAULT_SERVE_PLUGINS), parse_options(args.option))
    live = None
    source = None
    classes = load_classes(args.classes)
    label_image = read_image(args.label_image, yuv_png=args.yuv_png) if args.label_image else None
    if args.log is not None:
        source = LogSource(args.log, sorted({*host.topics, topics.FRAME}))
        player = Player(iter(source), speed=args.speed or None, paused=args.paused)
        name = f"log {Path(args.log).name}"
        if source.recovery is not None:
            print(f"station: {source.recovery.describe()}", file=sys.stderr)
    else:
        from station.http import warn_if_exposed

        live = LiveSource(args.listen, bind=args.bind)
        player = Player(live.get, paused=args.paused)
        name = f"live {args.bind}:{live.port}"
        warn_if_exposed("live-stream listener", args.bind, live.port)
        print(f"listening for the stream on {args.bind}:{live.port}", flush=True)
    station = Station(host, player, live, args.label_dir, classes, label_image, name,
                      log=source)
    if args.at is not None:
        station.seek_time(args.at)
    try:
        server = make_server(station, args.port, args.bind)
    except BadInput:
        if live is not None:
            live.close()
        raise
    print(f"serving http://{args.bind}:{server.port}/", flush=True)
    serve(station, server, args.max_seconds)
    return 0


def cmd_label(args: argparse.Namespace) -> int:
    from station.labeler import class_counts, colourise, load_classes, parse_seed, read_image
    from station.labeler import seed_mask as make_mask
    from station.outputs import check_output_file, write_png_atomic

    out = check_output_file(args.out, "--out", overwrite=args.force)
    preview = (check_output_file(args.preview, "--preview", overwrite=args.force)
               if args.preview else None)
    classes = load_classes(args.classes)
    seeds = [parse_seed(s) for s in args.seed]
    frame = read_image(args.image, yuv_png=args.yuv_png,
                       size=_size(args.size) if args.size else None)
    mask = make_mask(frame, seeds, classes, args.tolerance)
    write_png_atomic(out, mask, rgb=False, what="--out", overwrite=args.force)
    if preview is not None:
        write_png_atomic(preview, colourise(mask, classes), what="--preview",
                         overwrite=args.force)
    counts = class_counts([mask], classes)
    print(f"wrote {out}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = OneLineParser(prog="station", description="monitor streams and logs")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)

    p = sub.add_parser("plugins", help="list the plugins")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_plugins)

    p = sub.add_parser("render", help="render a plugin's views of a log (or of the output "
                                      "folder of robotlib fuzzy / msi) to PNG or MP4")
    p.add_argument("log", metavar="LOG|DIR", help="a perception log; for the fuzzy and msi "
                                                  "plugins the --out folder of their command")
    p.add_argument("--plugin", required=True)
    p.add_argument("--option", action="append", default=[], metavar="K=V")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--at", type=float, metavar="T",
                   help="seconds from the log start (msi: the step)")
    g.add_argument("--every", type=int, metavar="N", help="a view after every N-th frame")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--video", action="store_true", help="one MP4 (mp4v) instead of PNGs")
    p.add_argument("--fps", type=float, default=15.0)
    p.add_argument("--force", action="store_true",
                   help="replace a previous render's files in --out (other files are kept)")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("serve", help="a local web page of live views, and the labeler")
    p.add_argument("log", nargs="?")
    p.add_argument("--listen", type=_port, metavar="PORT", help="receive the live stream")
    p.add_argument("--port", type=_port, default=8765, metavar="HTTP_PORT", help="0: any free")
    p.add_argument("--bind", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--plugin", action="append", default=[])
    p.add_argument("--option", action="append", default=[], metavar="K=V")
    p.add_argument("--speed", type=float, default=1.0, help="replay speed; 0 = fast as possible")
    p.add_argument("--paused", action="store_true", help="start paused")
    p.add_argument("--at", type=float, metavar="T",
                   help="open at T seconds from the log start (the frame shown at T)")
    p.add_argument("--label-dir", default="labels")
    p.add_argument("--label-image", help="an image to label (else grab a camera frame)")
    p.add_argument("--yuv-png", action="store_true", help="the label image is YUV in RGB")
    p.add_argument("--classes", help="colour classes JSON file")
    p.add_argument("--max-seconds", type=float, help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_serve)

    p = sub.add_parser("label", help="make a label mask from seed points")
    p.add_argument("image")
    p.add_argument("--seed", action="append", default=[], metavar="X,Y,CLASS", required=True)
    p.add_argument("--out", required=True, metavar="MASK.png")
    p.add_argument("--classes", help="colour classes JSON file")
    p.add_argument("--tolerance", type=int, default=12, help="YUV code values")
    p.add_argument("--yuv-png", action="store_true", help="the PNG holds Y, U, V in R, G, B")
    p.add_argument("--size", help="WxH of a raw .yuv image")
    p.add_argument("--preview", help="also write the mask in display colours")
    p.add_argument("--force", action="store_true", help="replace an existing --out/--preview")
    p.set_defaults(func=cmd_label)
    return ap


def main(argv: list[str] | None = None) -> int:
    escape_unencodable_output()
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return run_reporting(args.func, args, f"station {args.command}", bad_input="")
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
