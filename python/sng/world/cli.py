"""``sng-world``: generate datasets, preview scenes, build maps.

    sng-world generate --out DIR --scenes N --seed S [--map FILE] [--workers W]
    sng-world preview --out FILE.png [--kind grid|roundabout|highway|osm | --map FILE] [--seed S]
    sng-world map --kind grid --seed S --out DIR
"""

from __future__ import annotations

import argparse
import sys


def _generate(args: argparse.Namespace) -> int:
    from sng.world.generate import GenerateConfig, generate

    cfg = GenerateConfig(scenes=args.scenes, seed=args.seed, scenes_per_map=args.scenes_per_map,
                         vehicles=args.vehicles, max_duration_s=args.duration,
                         kinds=tuple(args.kinds.split(",")), rear_camera=args.rear_camera,
                         map_file=args.map, workers=args.workers)
    m = generate(args.out, cfg, progress=not args.quiet)
    s = m["splits"]
    print(f"wrote {m['samples']} samples to {args.out}: train {s['train']['samples']}, "
          f"val {s['val']['samples']}, test {s['test']['samples']}")
    return 0


def _preview(args: argparse.Namespace) -> int:
    from sng.world.preview import preview

    path = preview(args.out, kind=args.kind, seed=args.seed, map_file=args.map,
                   time_s=args.time)
    print(f"wrote {path}")
    return 0


def _map(args: argparse.Namespace) -> int:
    from sng.world import maps

    print(maps.build_map(args.kind, args.seed, args.out))
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="sng-world", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("generate", help="generate a sharded dataset")
    g.add_argument("--out", required=True)
    g.add_argument("--scenes", type=int, required=True)
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--map", default=None, help="a SUMO .net.xml or an OSM file to use")
    g.add_argument("--workers", type=int, default=0, help="processes (0 = one per core)")
    g.add_argument("--scenes-per-map", type=int, default=5)
    g.add_argument("--vehicles", type=int, default=80)
    g.add_argument("--duration", type=float, default=60.0, help="[s] per scene at most")
    g.add_argument("--kinds", default="grid,roundabout,highway")
    g.add_argument("--rear-camera", action="store_true")
    g.add_argument("--quiet", action="store_true")
    g.set_defaults(fn=_generate)
    v = sub.add_parser("preview", help="bird's-eye view + front camera of one scene frame")
    v.add_argument("--out", required=True)
    v.add_argument("--kind", default="grid")
    v.add_argument("--map", default=None)
    v.add_argument("--seed", type=int, default=0)
    v.add_argument("--time", type=float, default=10.0, help="[s] scene time of the frame")
    v.set_defaults(fn=_preview)
    m = sub.add_parser("map", help="build one map")
    m.add_argument("--kind", required=True)
    m.add_argument("--seed", type=int, default=0)
    m.add_argument("--out", required=True)
    m.set_defaults(fn=_map)
    args = p.parse_args(argv)
    try:
        return args.fn(args)
    except ValueError as err:
        print(f"sng-world: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
