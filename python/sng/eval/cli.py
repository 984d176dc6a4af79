"""sng-eval: evaluate planners and write JSON, a markdown table and plots under --out.

    sng-eval handmade --out runs/eval_handmade
    sng-eval openloop --data data/world --split val --out runs/eval_val [--limit N]
    sng-eval openloop --map MAP.net.xml|DIR --scenes 8 --seed 0 --out runs/eval_map
    sng-eval diagnose --map MAP.net.xml|DIR --scenes 20 --out runs/diag  # or --data DIR
    sng-eval closedloop --suite default --seed 0 --out runs/eval_cl
    sng-eval closedloop --map MAP.net.xml|MAP.osm|DIR --routes 4 --seed 0 --out runs/eval_map
    sng-eval junctions --data DIR [DIR ...] --out runs/eval_junctions \
        --planners sng=model:models/sng_vla_tiny.pt,cmd=model:models/transfuser_command.pt \
        --compare sng cmd
    sng-eval models-table [--check]
    sng-eval onpolicy --planner node_noguard:M.pt --map TRAIN_MAPS_DIR --routes 4 --out DIR

--planners takes a comma list of expert_replay, constant_velocity, pdm_closed, path_oracle,
model:PATH.pt (an exported TorchScript model, see sng.eval.model_planner; its plans smoothed as
the node smooths them), model_raw:PATH.pt (the same model's raw output), node:PATH.pt (the C++
node sng_planner with its guard, row "node") and node_noguard:PATH.pt (the node with the guard
off: the model alone, row "model_alone"); `junctions` also
takes LABEL=PLANNER and model:A.pt+B.pt (or a glob) for several training seeds of one recipe.

Each subcommand imports its implementation when it runs (torch, SUMO and the world take
seconds to import), so ``--help`` answers at once; those are this module's only imports inside
functions.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

import numpy as np

from sng.cli import run
from sng.eval import report
from sng.eval.evaluate import PDM_KEYS, evaluate_open_loop
from sng.eval.planners import ConstantVelocity, ExpertReplay, PdmClosedPlanner, Planner

DEFAULT_PLANNERS = "expert_replay,constant_velocity,pdm_closed"


def node_config_lines(text: str | None) -> str:
    """--node-config "KEY = VALUE; KEY = VALUE" as config-file lines (sng_planner checks them)."""
    lines = [t.strip() for t in (text or "").split(";") if t.strip()]
    for line in lines:
        if "=" not in line:
            raise ValueError(f"--node-config: expected KEY = VALUE, got {line!r}")
    return "".join(line + "\n" for line in lines)


def node_planners(name: str, noise: str | None = None, noise_seed: int = 0,
                  config: str = "") -> list[Planner]:
    """node:PATH (sng_planner with the guard: row "node") or node_noguard:PATH (the guard off,
    the model alone with the collision check's braking: row "model_alone"); with `noise` a second
    planner with those inputs (sng.runtime.input_noise), row "<row>+noise"; `config`: extra
    config-file lines for both (node_config_lines)."""
    from sng.runtime.eval_planner import CppPlanner
    from sng.runtime.input_noise import InputNoise

    kind, _, path = name.partition(":")
    if not path:
        raise ValueError(f"--planners: {kind}: expected {kind}:PATH.pt, got {name!r}")
    if not Path(path).is_file():
        raise ValueError(f"--planners: {kind}: model file {path} not found")
    guard = kind == "node"
    row = "node" if guard else "model_alone"
    out: list[Planner] = [CppPlanner(path, guard=guard, name=row, config=config)]
    if noise is not None:
        out.append(CppPlanner(path, guard=guard, name=f"{row}+noise", config=config,
                              noise=InputNoise.parse(noise), noise_seed=noise_seed))
    return out


def make_planners(spec: str, noise: str | None = None, noise_seed: int = 0,
                  node_config: str = "") -> list[Planner]:
    out: list[Planner] = []
    for name in [s.strip() for s in spec.split(",") if s.strip()]:
        if name == "expert_replay":
            out.append(ExpertReplay())
        elif name == "constant_velocity":
            out.append(ConstantVelocity())
        elif name == "pdm_closed":
            out.append(PdmClosedPlanner())
        elif name == "path_oracle":
            from sng.eval.path_oracle import PathOracle

            out.append(PathOracle())
        elif name.startswith(("node:", "node_noguard:")):
            out.extend(node_planners(name, noise, noise_seed, node_config))
        elif name.startswith(("model:", "model_raw:")):
            from sng.eval.model_planner import TorchScriptPlanner

            kind, _, path = name.partition(":")
            out.append(TorchScriptPlanner(Path(path), smooth=kind == "model"))
        else:
            raise ValueError(f"--planners: unknown planner {name!r}; known: expert_replay, "
                             "constant_velocity, pdm_closed, path_oracle, model:PATH, "
                             "model_raw:PATH, node:PATH, node_noguard:PATH")
    if not out:
        raise ValueError("--planners: empty list")
    return out


OPENLOOP_COLUMNS = [("pdms", "PDMS", 100), ("nc", "NC", 100), ("dac", "DAC", 100),
                    ("ttc", "TTC", 100), ("c", "C", 100), ("ep", "EP", 100),
                    ("route_adherence", "route adh.", 100), ("wrong_branch_rate", "wrong br.", 100),
                    ("nav_success", "nav succ.", 100), ("l2_1s", "L2 1s", 1),
                    ("l2_2s", "L2 2s", 1), ("l2_3s", "L2 3s", 1), ("b2d_avg_l2", "Avg.L2", 1)]


def write_openloop(out: Path, scenes, reports, gallery_size: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    flat = {}
    for r in reports:
        nav = r.summary["navigation"]
        flat[r.name] = {**{k: r.summary[k] for k in PDM_KEYS},
                        "route_adherence": nav["route_adherence"],
                        "wrong_branch_rate": nav["wrong_branch_rate"],
                        "nav_success": nav["success_rate"], **r.summary.get("openloop", {})}
    report.write_json(out / "openloop.json", {
        "summary": {r.name: r.summary for r in reports},
        "per_scene": {r.name: r.per_scene for r in reports}})
    table = report.markdown_table(flat, OPENLOOP_COLUMNS)
    (out / "openloop.md").write_text(f"# Open-loop evaluation ({len(scenes)} scenes)\n\n"
                                     "PDM metrics, navigation and success in %, L2 in m.\n\n"
                                     + table)
    report.bar_plot(out / "openloop_metrics.png", flat, list(PDM_KEYS) + ["route_adherence",
                    "nav_success"], "open-loop metrics (0..1)")
    for r in reports:
        worst = np.argsort([row["pdms"] for row in r.per_scene], kind="stable")[:gallery_size]
        report.gallery(out / f"worst_{report.file_stem(r.name)}.png", [scenes[i] for i in worst],
                       [r.plans[i] for i in worst], [r.simulated[i] for i in worst],
                       [f"{scenes[i].scene_id} PDMS {r.per_scene[i]['pdms']:.2f}" for i in worst])
    print(table)


@contextlib.contextmanager
def closing_planners(planners: list[Planner]):
    """The planners, closed afterwards (the node planners end their sng_planner process)."""
    try:
        yield planners
    finally:
        for p in planners:
            if hasattr(p, "close"):
                p.close()


def cmd_handmade(args: argparse.Namespace) -> int:
    from sng.eval.handmade import handmade_suite

    scenes = handmade_suite()
    with closing_planners(make_planners(args.planners)) as planners:
        reports = evaluate_open_loop(scenes, planners, progress=not args.quiet)
    write_openloop(Path(args.out), scenes, reports, args.gallery)
    return 0


def load_openloop_scenes(args: argparse.Namespace) -> tuple[list, list, list[dict]]:
    """Scenes, samples and where each sample is ({"split", "sample_index"}) for openloop and
    diagnose: of --data (one split: --split or choose_split's), or of the dataset generated from
    --map into OUT/dataset (every split with samples, --limit spread over them by size)."""
    from sng.eval.data import choose_split, load_scenes
    from sng.eval.openloop import generate_map_dataset, splits_with_samples

    if args.map is not None:
        root = generate_map_dataset(
            args.map, Path(args.out), scenes=args.scenes, seed=args.seed,
            scenes_per_map=args.scenes_per_map, duration_s=args.duration,
            vehicles=args.vehicles, min_route_m=args.min_route_m, max_route_m=args.max_route_m,
            families=_families(args.families), workers=args.workers, progress=not args.quiet)
        splits = ([args.split] if args.split not in (None, "all")
                  else splits_with_samples(root))
        if not args.quiet:
            print(f"sng-eval {args.command}: generated {root} (splits {', '.join(splits)})",
                  file=sys.stderr)
    else:
        root = Path(args.data)
        if args.split == "all":
            choose_split(root, None if splits_with_samples(root) else "val")  # none: an error
            splits = splits_with_samples(root)
        else:
            split, note = choose_split(root, args.split)
            if note:
                print(f"sng-eval {args.command}: {note}", file=sys.stderr)
            splits = [split]
    sizes = _split_sizes(root, splits)
    total = sum(sizes.values())
    scenes, samples, where = [], [], []
    for split in splits:
        limit = None if args.limit is None else max(1, round(args.limit * sizes[split] / total))
        sc, sa = load_scenes(root, split, limit, progress=not args.quiet)
        scenes += sc
        samples += sa
        where += [{"split": split, "sample_index": i if limit is None else None,
                   "t_s": round(float(s.t), 2)} for i, s in enumerate(sa)]
    return scenes, samples, where


def _split_sizes(root: Path, splits: list[str]) -> dict[str, int]:
    from sng.world.dataset import load_manifest

    shards = load_manifest(root)["shards"]
    return {k: sum(int(s["samples"]) for s in shards if s["split"] == k) for k in splits}


def _families(text: str | None) -> tuple[str, ...] | None:
    """--families "motorway,junction" as a tuple (checked by GenerateConfig); None: any."""
    if text is None:
        return None
    return tuple(f.strip() for f in text.split(",") if f.strip())


def cmd_openloop(args: argparse.Namespace) -> int:
    scenes, samples, _ = load_openloop_scenes(args)
    with closing_planners(make_planners(args.planners)) as planners:
        reports = evaluate_open_loop(scenes, planners, samples, progress=not args.quiet)
    write_openloop(Path(args.out), scenes, reports, args.gallery)
    return 0


def cmd_diagnose(args: argparse.Namespace) -> int:
    from sng.eval.diagnose import diagnose_planner, table, worst_table
    from sng.eval.reference import ReferencePlanner

    scenes, samples, where = load_openloop_scenes(args)
    reference = ReferencePlanner()
    with closing_planners(make_planners(args.planners)) as planners:
        reports = evaluate_open_loop(scenes, planners, samples, reference=reference,
                                     progress=not args.quiet)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    diagnoses = []
    for r in reports:
        results = reference.score_many_with_reference(scenes, [p[None] for p in r.plans])
        diagnoses.append(diagnose_planner(r.name, scenes, results, where, worst=args.worst))
    report.write_json(out / "diagnose.json", {
        "source": {"map": args.map, "data": args.data, "seed": args.seed if args.map else None},
        "planners": diagnoses})
    text = table(diagnoses) + "\n" + "\n".join(worst_table(d, args.show) for d in diagnoses)
    (out / "diagnose.md").write_text(f"# PDMS lost by cause ({len(scenes)} samples)\n\n"
                                     "PDMS lost in points of the mean PDMS; the causes add up "
                                     "to 100 - PDMS (sng.eval.diagnose).\n\n" + text)
    print(text)
    return 0


def cmd_closedloop(args: argparse.Namespace) -> int:
    from sng.eval.closed_loop import run_suite_cli

    if args.input_noise is not None:
        from sng.runtime.input_noise import InputNoise

        InputNoise.parse(args.input_noise)  # a bad spec stops before any node starts
    node_config = node_config_lines(args.node_config)
    with closing_planners(make_planners(args.planners, args.input_noise,
                                        args.input_noise_seed, node_config)) as planners:
        return run_suite_cli(args, planners)


def cmd_onpolicy(args: argparse.Namespace) -> int:
    from sng.eval.closed_loop import cli_specs
    from sng.eval.onpolicy import collect

    planners = make_planners(args.planner, None, 0, node_config_lines(args.node_config))
    if len(planners) != 1:
        raise ValueError(f"--planner: one planner, got {args.planner!r}")
    out = Path(args.out)
    (out / "maps").mkdir(parents=True, exist_ok=True)
    args.suite = None
    specs = cli_specs(args, out / "maps")
    with closing_planners(planners) as (planner,):
        manifest = collect(specs, planner, out, progress=not args.quiet)
    print(f"{manifest['samples']} samples from {len(specs)} routes in {out}")
    return 0


def cmd_junctions(args: argparse.Namespace) -> int:
    from sng.eval.junctions import JunctionConfig, markdown, parse_groups, run_benchmark

    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    cfg = JunctionConfig(splits=tuple(s.strip() for s in args.splits.split(",") if s.strip()),
                         cluster_by=args.cluster_by, resamples=args.resamples,
                         confidence=args.confidence, seed=args.bootstrap_seed, limit=args.limit)
    roots = [Path(d) for d in args.data]
    for r in roots:
        if not (r / "manifest.json").is_file():
            raise ValueError(f"--data: {r} has no manifest.json (a dataset written by sng-world)")
    groups = parse_groups(args.planners, lambda s: make_planners(s)[0])
    rep, rows = run_benchmark(roots, groups, cfg, [tuple(c) for c in args.compare or []])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report.write_json(out / "junctions.json", rep)
    report.write_json(out / "junctions_samples.json", rows)
    text = markdown(rep)
    (out / "junctions.md").write_text(text)
    print(text)
    return 0


def cmd_models_table(args: argparse.Namespace) -> int:
    import sng
    from sng.eval.models_table import update_readme

    models_dir = Path(args.models_dir) if args.models_dir else sng.REPO_ROOT / "models"
    changed = update_readme(models_dir, check=args.check)
    if args.check and changed:
        print(f"sng-eval: {models_dir}/README.md is out of date with its JSON "
              "(run sng-eval models-table)", file=sys.stderr)
        return 1
    return 0


def add_dataset_options(p: argparse.ArgumentParser) -> None:
    """openloop / diagnose: a dataset (--data) or a user map to generate one from (--map)."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--data", default=None, help="dataset root written by sng-world")
    src.add_argument("--map", default=None,
                     help="instead of --data: a SUMO .net.xml / .net.xml.gz or OSM .osm / "
                          ".osm.pbf map, or a folder of them; a small seeded dataset is "
                          "generated from it into OUT/dataset (sng-world generate) and every "
                          "split with samples is scored")
    p.add_argument("--split", default=None,
                   help="train, val, test or all (every split with samples) (--data: default "
                        "val; when val has no samples and one split has, that one, said on "
                        "stderr; --map: default all)")
    p.add_argument("--limit", type=int, default=None,
                   help="score this many samples, spread evenly over the split(s)")
    g = p.add_argument_group("--map generation (sng-world generate's options)")
    g.add_argument("--scenes", type=int, default=8, help="scenes to simulate (default 8)")
    g.add_argument("--seed", type=int, default=0,
                   help="dataset seed: routes and traffic follow from it (default 0)")
    g.add_argument("--scenes-per-map", type=int, default=4,
                   help="scenes per shard; one map gives splits by shard (default 4)")
    g.add_argument("--duration", type=float, default=30.0, help="[s] per scene at most "
                   "(default 30)")
    g.add_argument("--vehicles", type=int, default=40,
                   help="background vehicles per scene, at most one per 50 m of lane "
                        "(default 40)")
    g.add_argument("--min-route-m", type=float, default=250.0,
                   help="[m] shortest route (default 250; a map without one tries half of it)")
    g.add_argument("--max-route-m", type=float, default=900.0,
                   help="[m] longest route (default 900)")
    g.add_argument("--families", default=None, metavar="FAMILY[,FAMILY...]",
                   help="routes of these scene families only (motorway, junction, roundabout)")
    g.add_argument("--workers", type=int, default=1,
                   help="generation processes (default 1; 0 = one per core)")


def add_route_draw_options(p: argparse.ArgumentParser) -> None:
    """How routes are drawn on a --map (closedloop --map, onpolicy): closed_loop.map_suite_specs."""
    p.add_argument("--min-route-m", type=float, default=None,
                   help="[m] --map: shortest route (default 100; a map without one tries half "
                        "of it)")
    p.add_argument("--max-route-m", type=float, default=None,
                   help="[m] --map: longest route (default 300)")
    p.add_argument("--families", default=None, metavar="FAMILY[,FAMILY...]",
                   help="--map: routes of these scene families only (motorway, junction, "
                        "roundabout; as sng-world generate --families)")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every subcommand (each sets ``fn``, run by ``sng.cli.run``)."""
    parser = argparse.ArgumentParser(prog="sng-eval", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    for name, fn, helptext in (("handmade", cmd_handmade, "the hand-made sanity scenes"),
                               ("openloop", cmd_openloop, "samples of a world dataset, or of "
                                "one generated from a user map (--map)"),
                               ("closedloop", cmd_closedloop, "the closed-loop route suite"),
                               ("diagnose", cmd_diagnose, "PDMS lost by cause (NC, DAC, TTC, "
                                "EP, comfort) and the worst samples, on a dataset or a map")):
        p = sub.add_parser(name, help=helptext)
        p.set_defaults(fn=fn)
        default = "expert_replay" if name == "diagnose" else DEFAULT_PLANNERS
        p.add_argument("--planners", default=default,
                       help=f"comma list of planners (default {default})")
        p.add_argument("--out", required=True,
                       help="output folder (with --map also the generated dataset, OUT/dataset)"
                       if name in ("openloop", "diagnose") else "output folder")
        if name == "diagnose":
            p.add_argument("--worst", type=int, default=20,
                           help="worst samples per planner described in diagnose.json "
                                "(default 20)")
            p.add_argument("--show", type=int, default=10,
                           help="of those, rows in the printed table (default 10)")
        else:
            p.add_argument("--gallery", type=int, default=8,
                           help="worst scenes drawn per planner")
        if name in ("handmade", "openloop", "diagnose"):
            p.add_argument("--quiet", action="store_true",
                           help="no progress bars and timing lines (stderr)")
        if name in ("openloop", "diagnose"):
            add_dataset_options(p)
        if name == "closedloop":
            p.add_argument("--suite", default=None,
                           help="route suite name: smoke or default (default: default)")
            p.add_argument("--map", default=None,
                           help="instead of --suite: a SUMO .net.xml / .net.xml.gz or OSM .osm / "
                                ".osm.pbf map, or a folder of them; a suite of routes drawn on "
                                "each map (seeded by --seed), results also per map")
            p.add_argument("--seed", type=int, default=0, help="suite seed (routes, traffic)")
            p.add_argument("--routes", type=int, default=None,
                           help="--suite: the first N routes only; --map: N routes per map "
                                "(default 4)")
            add_route_draw_options(p)
            p.add_argument("--input-noise", default=None, metavar="LEVEL[,FIELD=VALUE...]",
                           help="also run every node planner with noisy inputs (row +noise): "
                                "a level of sng.runtime.input_noise (none, realistic) and/or "
                                "InputNoise fields, e.g. realistic,drop_prob=0.1")
            p.add_argument("--input-noise-seed", type=int, default=0,
                           help="seed of the input noise (with each route's scene seed)")
            p.add_argument("--node-config", default=None, metavar="'KEY = VALUE[; ...]'",
                           help="config-file lines for every node planner, e.g. "
                                "'guard_corridor_m = 0.5' (cpp/runtime/README.md)")
    o = sub.add_parser("onpolicy", help="on-policy training data (DAgger): a planner drives "
                       "routes on your training maps, the expert labels its states")
    o.set_defaults(fn=cmd_onpolicy)
    o.add_argument("--planner", required=True,
                   help="the planner that drives (one of --planners' kinds, e.g. "
                        "node_noguard:models/sng_vla_tiny.pt)")
    o.add_argument("--map", required=True,
                   help="a SUMO .net.xml / OSM map or a folder of them: training maps only "
                        "(never the evaluation suites' or the benchmark's)")
    o.add_argument("--routes", type=int, default=None, help="routes per map (default 4)")
    o.add_argument("--seed", type=int, default=0, help="route and traffic seed")
    add_route_draw_options(o)
    o.add_argument("--node-config", default=None, metavar="'KEY = VALUE[; ...]'",
                   help="config-file lines for a node planner")
    o.add_argument("--out", required=True,
                   help="output dataset folder (manifest.json, train/, maps/, routes/); a "
                        "stopped run resumes there")
    o.add_argument("--quiet", action="store_true", help="no progress lines (stderr)")
    j = sub.add_parser("junctions", help="junction benchmark: navigation following and "
                       "responsiveness with cluster-bootstrap intervals")
    j.set_defaults(fn=cmd_junctions)
    j.add_argument("--data", required=True, nargs="+",
                   help="dataset roots written by sng-world, on maps the planners never saw")
    j.add_argument("--planners", default="expert_replay,constant_velocity,path_oracle",
                   help="comma list of [LABEL=]PLANNER; model:A.pt+B.pt or model:GLOB = "
                        "training seeds of one recipe (default: the reference planners)")
    j.add_argument("--out", required=True,
                   help="output folder (junctions.json, junctions.md, junctions_samples.json)")
    j.add_argument("--splits", default="train,val,test",
                   help="comma list of splits scanned (default all: the maps are all unseen)")
    j.add_argument("--cluster-by", default="scene", choices=("scene", "map"),
                   help="bootstrap resampling unit (default scene: frames of one drive are "
                        "correlated; map is more conservative)")
    j.add_argument("--resamples", type=int, default=2000, help="bootstrap replicates")
    j.add_argument("--confidence", type=float, default=0.95, help="interval level")
    j.add_argument("--bootstrap-seed", type=int, default=0, help="bootstrap generator seed")
    j.add_argument("--limit", type=int, default=None,
                   help="at most this many junction samples, spread evenly (smoke tests)")
    j.add_argument("--compare", nargs=2, action="append", metavar=("A", "B"),
                   help="paired difference A - B of two planner labels (repeatable)")
    j.add_argument("--threads", type=int, default=1,
                   help="torch threads for model planners (0 = torch's default)")
    t = sub.add_parser("models-table", help="render models/README.md's tables from the "
                       "models' evaluation JSON")
    t.set_defaults(fn=cmd_models_table)
    t.add_argument("--models-dir", default=None,
                   help="folder with the model JSON files and README.md (default: the "
                        "repository's models/)")
    t.add_argument("--check", action="store_true",
                   help="only report whether README.md is up to date (exit 1 if not)")
    return parser


def main(argv: list[str] | None = None) -> int:
    return run(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
