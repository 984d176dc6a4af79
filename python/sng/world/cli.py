"""``sng-world``: generate datasets, merge the parts of a split run, preview scenes, build maps.

    sng-world generate --out DIR --scenes N --seed S [--recipe default|junctions|benchmark]
                       [--map FILE|DIR] [--min-route-m M] [--max-route-m M]
                       [--families motorway,junction,roundabout]
                       [--workers W] [--shard-index I --num-shards N]
    sng-world merge OUT PART [PART ...]
    sng-world preview --out FILE.png [--kind grid|roundabout|highway|osm | --map FILE|DIR]
                      [--seed S]
    sng-world map --kind grid|roundabout|highway|osm|osm:AREA --seed S --out DIR

Each subcommand imports its implementation when it runs (torch, SUMO and the world take
seconds to import), so ``--help`` answers at once; those are this module's only imports inside
functions.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sng.cli import run


def _generate(args: argparse.Namespace) -> int:
    from sng.world.generate import GenerateConfig, generate

    cfg = GenerateConfig(scenes=args.scenes, seed=args.seed, scenes_per_map=args.scenes_per_map,
                         vehicles=args.vehicles, max_duration_s=args.duration,
                         kinds=tuple(args.kinds.split(",")) if args.kinds else None,
                         rear_camera=args.rear_camera,
                         map_file=args.map, workers=args.workers, recipe=args.recipe,
                         narrow_camera=not args.no_narrow_camera,
                         scenes_per_shard=args.scenes_per_shard, shard_index=args.shard_index,
                         num_shards=args.num_shards, min_route_m=args.min_route_m,
                         max_route_m=args.max_route_m,
                         families=_families(args.families))
    m = generate(args.out, cfg, progress=not args.quiet)
    if cfg.num_shards > 1:
        n = sum(r["samples"] for r in m["results"])
        print(f"wrote part {cfg.shard_index} of {cfg.num_shards} ({len(m['tasks'])} shards, "
              f"{n} samples) to {args.out}; merge the parts with: sng-world merge OUT PART...")
        return 0
    _summary(m, args.out)
    return 0


def _families(text: str | None) -> tuple[str, ...] | None:
    """--families "motorway,junction" as a tuple (checked by GenerateConfig); None: any."""
    if text is None:
        return None
    return tuple(f.strip() for f in text.split(",") if f.strip())


def _summary(m: dict, out: str) -> None:
    s = m["splits"]
    print(f"wrote {m['samples']} samples to {out}: train {s['train']['samples']}, "
          f"val {s['val']['samples']}, test {s['test']['samples']}")
    print("maneuvers: " + ", ".join(f"{k} {v}" for k, v in m["maneuver_histogram"].items()))


def _merge(args: argparse.Namespace) -> int:
    from sng.world.generate import merge

    _summary(merge(args.out, args.parts), args.out)
    return 0


def _preview(args: argparse.Namespace) -> int:
    from sng.world.maps import user_map_files, user_map_name
    from sng.world.preview import preview

    if args.map and Path(args.map).is_dir():
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise ValueError(f"--out: {out} is a file; with --map FOLDER it names a folder")
        out.mkdir(parents=True, exist_ok=True)
        for f in user_map_files(args.map):
            path = preview(out / f"{user_map_name(f)}.png", seed=args.seed, map_file=str(f),
                           time_s=args.time)
            print(f"wrote {path}")
        return 0
    path = preview(args.out, kind=args.kind, seed=args.seed, map_file=args.map,
                   time_s=args.time)
    print(f"wrote {path}")
    return 0


def _map(args: argparse.Namespace) -> int:
    from sng.world import maps

    if args.kind.startswith("osm:"):
        print(maps.build_osm_area(args.kind[4:], args.out))
    else:
        print(maps.build_map(args.kind, args.seed, args.out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The parser of every subcommand (each sets ``fn``, run by ``sng.cli.run``)."""
    p = argparse.ArgumentParser(prog="sng-world", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("generate", help="generate a sharded dataset")
    g.add_argument("--out", required=True,
                   help="dataset folder (manifest.json, shards, splits); created if missing")
    g.add_argument("--scenes", type=int, required=True, help="scenes to simulate in all")
    g.add_argument("--seed", type=int, default=0,
                   help="dataset seed: maps, routes and traffic follow from it (default 0)")
    g.add_argument("--map", default=None,
                   help="a SUMO .net.xml / .net.xml.gz or an OSM .osm / .osm.pbf to use, or a "
                        "folder of them (copied into the dataset's maps/, named by their "
                        "content hash; with 3 or more maps val and test get maps of their own)")
    g.add_argument("--min-route-m", type=float, default=250.0,
                   help="[m] shortest route of a scene (default 250; a map without one tries "
                        "half of it)")
    g.add_argument("--max-route-m", type=float, default=900.0,
                   help="[m] longest route of a scene (default 900)")
    g.add_argument("--families", default=None, metavar="FAMILY[,FAMILY...]",
                   help="routes of these scene families only: motorway (half of its length or "
                        "more on highway edges), junction (a turn or straight crossing at a "
                        "junction), roundabout (default: any route)")
    g.add_argument("--workers", type=int, default=0, help="processes (0 = one per core)")
    g.add_argument("--scenes-per-map", type=int, default=5,
                   help="scenes driven on each generated map (default 5)")
    g.add_argument("--vehicles", type=int, default=80,
                   help="background vehicles per scene, at most one per 50 m of lane "
                        "(default 80)")
    g.add_argument("--duration", type=float, default=60.0, help="[s] per scene at most")
    g.add_argument("--kinds", default=None,
                   help="map kinds (default recipe: grid,roundabout,highway; others: + osm)")
    g.add_argument("--rear-camera", action="store_true",
                   help="also render the rear camera (image_rear)")
    g.add_argument("--recipe", default="default", choices=("default", "junctions", "benchmark"),
                   help="default: every 2 Hz frame a sample, maps cycling through --kinds; "
                        "junctions: the training set made for junctions (fixed map list, "
                        "maneuver-balanced sampling); benchmark: junction scenes on maps from "
                        "the reserved seed range no training recipe uses (sng.world.generate)")
    g.add_argument("--no-narrow-camera", action="store_true",
                   help="leave out the narrow front camera (image_front_narrow)")
    g.add_argument("--scenes-per-shard", type=int, default=6,
                   help="junctions / benchmark recipes: scenes per shard (= per task)")
    g.add_argument("--shard-index", type=int, default=0,
                   help="this machine's part of a split run (0-based)")
    g.add_argument("--num-shards", type=int, default=1,
                   help="parts of a split run (each writes part.json; then sng-world merge)")
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    g.set_defaults(fn=_generate)
    mg = sub.add_parser("merge", help="merge the parts of a split run into one dataset")
    mg.add_argument("out", help="the merged dataset's folder (may be one of the parts)")
    mg.add_argument("parts", nargs="+", help="the parts' folders (each with part.json)")
    mg.set_defaults(fn=_merge)
    v = sub.add_parser("preview", help="the whole map with the route, and bird's-eye view, "
                       "front camera and SNG text of one scene frame")
    v.add_argument("--out", required=True, help="PNG file to write")
    v.add_argument("--kind", default="grid",
                   help="map kind to generate: grid, roundabout, highway or osm (default grid)")
    v.add_argument("--map", default=None,
                   help="a SUMO .net.xml / .net.xml.gz or an OSM file to use instead of --kind; "
                        "or a folder of them: then --out is a folder, one "
                        "<map name>_<content hash>.png per map")
    v.add_argument("--seed", type=int, default=0, help="map and scene seed (default 0)")
    v.add_argument("--time", type=float, default=None,
                   help="[s] scene time of the frame (default: the expert 25 m before the "
                        "route's first maneuver)")
    v.set_defaults(fn=_preview)
    m = sub.add_parser("map", help="build one map")
    m.add_argument("--kind", required=True, help="grid, roundabout, highway, osm or osm:AREA "
                   "(an OSM area of sng.world.maps.OSM_AREAS, e.g. osm:helsinki_r1c1)")
    m.add_argument("--seed", type=int, default=0,
                   help="map seed (default 0; not used by osm:AREA)")
    m.add_argument("--out", required=True, help="folder for the map's files")
    m.set_defaults(fn=_map)
    return p


def main(argv: list[str] | None = None) -> int:
    return run(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
