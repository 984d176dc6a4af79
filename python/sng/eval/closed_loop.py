"""Closed loop in the SUMO world: the runner (Bench2Drive-style metrics; their definitions in
docs/definitions.md section 5).

A planner (sng.eval.planners.Planner) drives the ego of `sng.world.closed_loop.ClosedLoopWorld`
through a fixed, seeded route suite (``SUITES``: suites as data, ``RouteSpec`` per route). At each
replan the runner turns the world's state into the planner-visible ``Observation``
(``observation_from_world``); planners never see the world's state. Every step goes into a
``sng.eval.closed_loop_metrics.RouteTally``, which scores the route (route completion,
infractions, speed relative to traffic, comfort of 20-frame segments);
``closed_loop_metrics.aggregate_closed_loop`` aggregates the suite (Driving Score, Success Rate,
Efficiency, Comfortness, Multi-Ability per scenario family). Same suite, same seed, same planner
-> same score (libsumo and the world are seeded; planners here are deterministic).

Planner compute is timed apart from the world so that the world's speed (sim seconds per wall
second, planner excluded) can be reported.
"""

from __future__ import annotations

import dataclasses
import math
import random
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sng.ego_motion import EgoMotion
from sng.eval import report
from sng.eval.closed_loop_metrics import (
    CLOSED_LOOP_COLUMNS,
    FAMILIES,
    RouteResult,
    RouteTally,
    aggregate_closed_loop,
    route_completion,
    route_families,
)
from sng.eval.config import PdmConfig
from sng.eval.planners import Observation, Planner, check_plan
from sng.eval.replans import score_replans
from sng.eval.scene import Scene
from sng.eval.simulation import TrackerEgo
from sng.geometry import clamped_spline, ego_to_world, world_to_ego
from sng.sample import FUTURE_DT_S, FUTURE_POSES
from sng.world import maps
from sng.world.camera import FRONT_NARROW_CAMERA
from sng.world.closed_loop import ClosedLoopWorld, WorldState
from sng.world.network import RoadNetwork
from sng.world.sampling import check_families
from sng.world.scene import SceneSpec, draw_route, route_speed_limit_mps

TIME_BASE_S = 30.0            # [s] route time budget: start, waiting at the first light
TIME_PER_M_S = 0.4            # [s/m] route time budget per metre (2.5 m/s on average)
ROUTE_DEVIATION_M = 30.0      # [m] farther from the route ends the run (CARLA: route deviation)


def time_budget_s(spec: RouteSpec, route_length_m: float) -> float:
    """[s] simulated time a route may take: proportional to its length, capped by the spec."""
    if not math.isfinite(route_length_m) or route_length_m < 0:
        raise ValueError(f"route_length_m must be finite and >= 0, got {route_length_m}")
    return min(spec.max_duration_s, TIME_BASE_S + TIME_PER_M_S * route_length_m)


@dataclass(frozen=True)
class RouteSpec:
    """One route of a suite: a generated map (kind, seed) or a user's map (``map_file``, kind
    "user"), and the scene seed (route, traffic)."""

    name: str
    map_kind: str
    map_seed: int
    seed: int
    vehicles: int = 30
    # time budget: TIME_BASE_S + TIME_PER_M_S x route length, at most max_duration_s (CARLA's
    # leaderboard also scales a route's timeout with its length: a fixed 90 s let a 470 m grid
    # route with three 60 s signal cycles time out while the expert waited at red lights)
    max_duration_s: float = 300.0
    min_route_m: float = 150.0
    max_route_m: float = 350.0
    scenario: str | None = None      # a staged event (sng.world.scenarios): its family's route
    map_file: str | None = None      # a user's map (sng.world.maps.load_user_map), kind "user"
    route_edges: tuple[str, ...] | None = None  # the route's edges (None: drawn from seed)

    @property
    def map_name(self) -> str:
        """The map's name in results: <kind><seed>, or a user map's content-hash name."""
        if self.map_file:
            return Path(self.map_file).name.split(".")[0]
        return f"{self.map_kind}{self.map_seed}"


def route_map_path(spec: RouteSpec, maps_dir: Path) -> Path:
    """The route's SUMO network in maps_dir: a generated map built once (<kind><seed>/), a
    user's map copied / converted there under its content-hash name (maps.load_user_map)."""
    if spec.map_file:
        src = Path(spec.map_file)
        if src.parent.resolve() == Path(maps_dir).resolve() and src.is_file():
            return src  # map_suite_specs put it there (an OSM conversion keeps the OSM's name)
        return maps.load_user_map(src, maps_dir)
    map_dir = Path(maps_dir) / f"{spec.map_kind}{spec.map_seed}"
    net = sorted(map_dir.glob("*.net.xml"))
    return net[0] if net else maps.build_map(spec.map_kind, spec.map_seed, map_dir)


SUITES: dict[str, list[RouteSpec]] = {
    # CI size: two short routes on a grid and a roundabout town.
    "smoke": [RouteSpec("grid0_r1", "grid", 0, 1, vehicles=15, max_duration_s=60.0,
                        min_route_m=100.0, max_route_m=200.0),
              RouteSpec("roundabout2_r1", "roundabout", 2, 1, vehicles=15, max_duration_s=60.0,
                        min_route_m=100.0, max_route_m=300.0)],
    # The default suite: 3 map kinds x 2 maps x 2 routes (12 routes) + 4 staged-event routes.
    # The roundabout towns are
    # maps 2 and 3 with routes of 100-300 m through a roundabout (the world's roundabout maps 0
    # and 1 have no such route).
    "default": [RouteSpec(f"{kind}{m}_r{r}", kind, m, 100 * m + r)
                for kind in ("grid", "highway") for m in (0, 1) for r in (1, 2)]
    + [RouteSpec(f"roundabout{m}_r{r}", "roundabout", m, r, min_route_m=100.0,
                 max_route_m=300.0) for m, rs in ((2, (1, 8)), (3, (4, 8))) for r in rs]
    # staged events (sng.world.scenarios): a broken-down car to pass (grid 0 has the long
    # multi-lane edges it needs) and a lead car braking hard
    + [RouteSpec(f"overtaking_grid0_r{r}", "grid", 0, r, scenario="overtaking") for r in (1, 2)]
    + [RouteSpec(f"brake_grid{m}_r{r}", "grid", m, r, scenario="emergency_brake")
       for m, r in ((0, 1), (1, 2))],
}


def shift_plan(plan: np.ndarray, plan_pose: np.ndarray, pose: np.ndarray,
               elapsed_s: float, plan_speed_mps: float = 0.0) -> np.ndarray:
    """A plan made at plan_pose (ego speed plan_speed_mps), elapsed_s ago, as an (8, 3) plan from
    pose now. Between the plan's poses it follows the same cubic spline as the PDM tracker's
    reference (smooth speed, no steps at the 0.5 s knots); past the horizon the last pose holds."""
    t = FUTURE_DT_S * np.arange(0, FUTURE_POSES + 1)
    q = np.minimum(elapsed_s + FUTURE_DT_S * np.arange(1, FUTURE_POSES + 1), t[-1])
    knots = np.concatenate([np.zeros((1, 3)), np.asarray(plan, float)])
    x = clamped_spline(t, knots[None, :, 0], np.array([plan_speed_mps]), q)[0][0]
    y = clamped_spline(t, knots[None, :, 1], np.zeros(1), q)[0][0]
    yaw = np.interp(q, t, np.unwrap(knots[:, 2]))
    shifted = ego_to_world(np.stack([x, y, yaw], -1), plan_pose)
    return world_to_ego(shifted, pose)


def scene_from_world(state: WorldState, name: str,
                     speed_limit_mps: float | None = None) -> Scene:
    """The world's state as a Scene (no future: the objects' is unknown)."""
    st = state.ego_state
    return Scene(scene_id=f"{name}@{state.t:.1f}", ego_pose=np.asarray(state.ego_pose, float),
                 ego_state=np.array([st["vx"], st["vy"], st["ax"], st["ay"]]),
                 route_xy=state.route_xy, drivable_area=list(state.drivable_area),
                 objects=np.asarray(state.objects, float).reshape(-1, 10),
                 lanes=list(state.lanes), lane_ids=list(state.lane_ids),
                 maneuvers=state.maneuvers, route_s=state.route_s,
                 traffic_lights=state.traffic_lights, speed_limit_mps=speed_limit_mps,
                 route_lanes=state.route_lanes)


def world_images(state: WorldState) -> dict[str, np.ndarray]:
    """The cameras the world rendered this step, by Observation.images name."""
    frames = {"front": state.image_front, "front_narrow": state.image_front_narrow}
    return {name: image for name, image in frames.items() if image is not None}


def observation_from_world(state: WorldState, scene: Scene,
                           privileged: bool = False) -> Observation:
    """What a planner sees of the world's state: ``scene`` (scene_from_world of it), the
    rendered cameras and the simulated time."""
    return Observation.from_scene(scene, privileged=privileged, images=world_images(state),
                                  t_s=float(state.t))


class WorldExpert:
    """Expert replay in closed loop: the world's own expert (privileged: it is bound to the world
    and reads the world's state, not the observation)."""

    name = "expert_replay"
    privileged = True

    def __init__(self) -> None:
        self.world: ClosedLoopWorld | None = None
        self.expert = None

    def plan(self, observation: Observation) -> np.ndarray:
        if self.expert is None or self.world is None:
            raise ValueError("expert_replay in closed loop needs the world (bind_world first)")
        return self.expert.plan(self.world.observe())

    def bind_world(self, world: ClosedLoopWorld) -> None:
        self.world = world
        self.expert = world.expert_planner()


def run_route(spec: RouteSpec, planner: Planner, maps_dir: Path, replan_every: int = 5,
              config: PdmConfig | None = None, score_plans: bool = True,
              replans_out: list | None = None,
              ego_motion: EgoMotion | None = None,
              on_replan: Callable[[ClosedLoopWorld, WorldState, np.ndarray], None] | None = None,
              render: bool = False) -> RouteResult:
    """Drive one route with the planner, replanning every replan_every 0.1 s steps (2 Hz).

    ``ego_motion``: how the world's ego follows the plans (default: the scorer's own tracker
    with this run's configuration, ``TrackerEgo(config)``: the ego drives each plan as the PDM
    score simulates it).

    With `replans_out`, every replan's (scene, plan) is appended to it (the input of
    `sng.eval.replans.score_replans`).

    With `score_plans`, every replan is also PDM-scored as a NAVSIM log sample would be
    (sng.eval.replans: objects' futures from the following replans), into RouteResult.pdm.

    ``on_replan(world, state, plan)`` is called after every replan (``sng.eval.onpolicy``
    records the planner's own states there); ``render`` renders the cameras for it even when
    the planner reads none."""
    cfg = config or PdmConfig()
    map_path = route_map_path(spec, maps_dir)
    scene_spec = SceneSpec(str(map_path), seed=spec.seed, vehicles=spec.vehicles,
                           max_duration_s=spec.max_duration_s, min_route_m=spec.min_route_m,
                           max_route_m=spec.max_route_m, scenario=spec.scenario,
                           route_edges=list(spec.route_edges) if spec.route_edges else None)
    needs_image = render or bool(getattr(planner, "needs_image", False))
    if render or "front_narrow" in getattr(planner, "cameras", ()):  # a model reading it
        scene_spec = dataclasses.replace(scene_spec, narrow_camera=FRONT_NARROW_CAMERA)
    world = ClosedLoopWorld(scene_spec, render=needs_image,
                            ego_motion=ego_motion if ego_motion is not None else TrackerEgo(cfg))
    tally = RouteTally(cfg)
    replan_scenes: list[Scene] = []
    replan_plans: list[np.ndarray] = []
    planner_s = 0.0
    world_s = 0.0
    privileged = planner_is_privileged(planner)
    try:
        t0 = time.perf_counter()
        state = world.reset()
        world_s += time.perf_counter() - t0
        if hasattr(planner, "bind_world"):
            planner.bind_world(world)
        # the route up to its goal, not the run-out past it that the world's plan goes on with
        route_length = float(world.route_end_s)
        budget_s = time_budget_s(spec, route_length)
        families = route_families(world.route, spec.scenario)
        s_start = float(state.route_s)
        plan, plan_pose, plan_t, plan_v = None, None, 0.0, 0.0
        deviated = False
        step = 0
        while not state.done and state.t < budget_s - 1e-9 and not deviated:
            if step % replan_every == 0 or plan is None:
                t0 = time.perf_counter()
                limit = route_speed_limit_mps(world.plan, state.route_s)
                scene = scene_from_world(state, spec.name, limit)
                plan = check_plan(planner.plan(observation_from_world(state, scene, privileged)),
                                  planner.name)
                planner_s += time.perf_counter() - t0
                replan_scenes.append(scene)
                replan_plans.append(plan)
                plan_pose, plan_t = np.asarray(state.ego_pose, float), state.t
                plan_v = float(state.ego_state["vx"])
                command = plan
                if on_replan is not None:
                    on_replan(world, state, plan)
            else:
                command = shift_plan(plan, plan_pose, np.asarray(state.ego_pose, float),
                                     state.t - plan_t, plan_v)
            t0 = time.perf_counter()
            result = world.step(command)
            world_s += time.perf_counter() - t0
            state = result.state
            step += 1
            deviated = bool(np.min(np.hypot(state.route_xy[:, 0] - state.ego_pose[0],
                                            state.route_xy[:, 1] - state.ego_pose[1]))
                            > ROUTE_DEVIATION_M)
            tally.add_step(state.ego_pose, state.ego_state["vx"], state.objects,
                           result.collisions, result.red_light, result.off_road,
                           result.progress_m,
                           lambda st=state: scene_from_world(st, "contact"))
        completion = route_completion(s_start, float(state.route_s), world.goal_s,
                                      tally.off_road_progress_m)
        sim_time = float(state.t)
        happened = world.scenario.happened if world.scenario is not None else None
        stats = planner.route_stats() if hasattr(planner, "route_stats") else None
        reasons = planner.route_reasons() if hasattr(planner, "route_reasons") else None
    finally:
        world.close()
    if replans_out is not None:
        replans_out.extend(zip(replan_scenes, replan_plans))
    pdm, scored = None, 0
    if score_plans and replan_scenes:
        scores = score_replans(replan_scenes, replan_plans)
        pdm, scored = scores["pdm"], scores["plans_scored"]
    return tally.result(spec.name, planner.name, route_length, completion, families, sim_time,
                        world_s, planner_s, scenario_happened=happened, pdm=pdm,
                        plans_scored=scored, planner_stats=stats,
                        planner_reasons=reasons)


def planner_is_privileged(planner: Planner) -> bool:
    return bool(getattr(planner, "privileged", False))


def suite_specs(suite: str, seed: int = 0, routes: int | None = None) -> list[RouteSpec]:
    """The suite's routes (the first `routes` only), every scene seed shifted by 1000 x seed."""
    if suite not in SUITES:
        raise ValueError(f"--suite: unknown suite {suite!r}; known: {sorted(SUITES)}")
    specs = SUITES[suite][:routes] if routes else SUITES[suite]
    return [RouteSpec(**{**asdict(s), "seed": s.seed + 1000 * seed}) for s in specs]


USER_MAP_ROUTES = 4             # routes per user map when --routes is not given
USER_MIN_ROUTE_M = 100.0        # [m] user-map routes: at least (short maps: down to half) ...
USER_MAX_ROUTE_M = 300.0        # [m] ... and at most
DISTINCT_ROUTE_TRIES = 5        # draws per route for one that no earlier route of the map has


def map_suite_specs(map_arg: str | Path, maps_dir: Path, seed: int = 0,
                    routes: int | None = None, min_route_m: float = USER_MIN_ROUTE_M,
                    max_route_m: float = USER_MAX_ROUTE_M, families: tuple[str, ...] | None = None,
                    vehicles: int = 30, max_duration_s: float = 300.0) -> list[RouteSpec]:
    """A suite from a user's map or a folder of maps (``maps.user_map_files``): per map,
    ``routes`` routes (USER_MAP_ROUTES when None) drawn on the map itself
    (``scene.draw_route``: lengths [min_route_m, max_route_m], scene ``families`` when given),
    seeded by the map's content-hash name and ``seed``; distinct routes where the map has them.
    Each map is copied / converted into ``maps_dir`` first (``maps.load_user_map``), which the
    specs then name. A map without such a route is an error naming it."""
    n = USER_MAP_ROUTES if routes is None else routes
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"--routes: need an integer >= 1 with --map, got {routes!r}")
    if not (math.isfinite(min_route_m) and math.isfinite(max_route_m)
            and 0.0 < min_route_m <= max_route_m):
        raise ValueError(f"--min-route-m, --max-route-m: need 0 < min <= max, got "
                         f"{min_route_m} and {max_route_m}")
    specs = []
    for src in maps.user_map_files(map_arg):
        net = maps.load_user_map(src, maps_dir)
        name = net.name.split(".")[0]
        try:
            rn = RoadNetwork(net)
        except ValueError as err:
            raise ValueError(f"--map: {src}: {err}") from None
        rng = random.Random(f"suite-{name}-{seed}")
        drawn: list[tuple[str, ...]] = []
        for i in range(n):
            for _ in range(DISTINCT_ROUTE_TRIES):
                try:
                    edges = tuple(draw_route(rn, rng, min_route_m, max_route_m, families).edges)
                except ValueError as err:
                    raise ValueError(f"--map: {src}: {err}") from None
                if edges not in drawn:
                    break
            drawn.append(edges)
            specs.append(RouteSpec(f"{name}_r{i}", "user", 0, 1000 * seed + i, vehicles=vehicles,
                                   max_duration_s=max_duration_s, min_route_m=min_route_m,
                                   max_route_m=max_route_m, map_file=str(net),
                                   route_edges=edges))
    return specs


def suite_replans(suite: str, planner: Planner, maps_dir: Path, seed: int = 0
                  ) -> dict[str, tuple[list[Scene], list[np.ndarray]]]:
    """Route name -> (the scene of every replan, its plan) of the planner driving the suite,
    as `run_suite` drives it (not scored: for analyses that score the replans themselves)."""
    out = {}
    for spec in suite_specs(suite, seed):
        replans: list = []
        run_route(spec, planner, maps_dir, score_plans=False, replans_out=replans)
        out[spec.name] = ([sc for sc, _ in replans], [np.asarray(p, float) for _, p in replans])
    return out


def run_suite(suite: str, planners: list[Planner], maps_dir: Path, seed: int = 0,
              routes: int | None = None) -> dict:
    """Every planner on every route of the suite. `seed` shifts every route's scene seed."""
    return run_specs(suite_specs(suite, seed, routes), planners, maps_dir)


def route_line(planner: Planner, index: int, count: int, result: RouteResult,
               wall_s: float) -> str:
    """One progress line of a driven route (run_suite_cli prints it on stderr)."""
    return (f"[closedloop] {planner.name} {index}/{count} {result.name}: "
            f"DS {100 * result.driving_score:.1f}, RC {100 * result.completion:.1f} %, "
            f"{'success' if result.success else 'no success'}, {result.sim_time_s:.0f} s "
            f"simulated in {wall_s:.0f} s")


def run_specs(specs: list[RouteSpec], planners: list[Planner], maps_dir: Path,
              progress: Callable[[str], None] | None = None) -> dict:
    """Every planner on every route: per planner the summary over all routes, the routes, and
    per map (RouteSpec.map_name) the summary over that map's routes ("maps"). ``progress``
    gets a line per route driven (route_line)."""
    out = {}
    for planner in planners:
        results = []
        for i, spec in enumerate(specs, 1):
            t0 = time.perf_counter()
            results.append(run_route(spec, planner, maps_dir))
            if progress is not None:
                progress(route_line(planner, i, len(specs), results[-1],
                                    time.perf_counter() - t0))
        per_map = {}
        for name in dict.fromkeys(s.map_name for s in specs):
            mine = [r for s, r in zip(specs, results) if s.map_name == name]
            per_map[name] = aggregate_closed_loop(mine, len(mine))
        out[planner.name] = {"summary": {**aggregate_closed_loop(results, len(specs)),
                                         **planner_description(planner)},
                             "routes": [r.as_dict() for r in results], "maps": per_map}
    return out


def planner_description(planner: Planner) -> dict:
    """What a row's planner was, for the report: the node's guard switch and input noise."""
    out = {}
    if hasattr(planner, "guard"):
        out["guard"] = bool(planner.guard)
    if getattr(planner, "config", ""):
        out["node_config"] = planner.config
    noise = getattr(planner, "noise", None)
    if hasattr(planner, "noise"):
        out["input_noise"] = noise.as_dict() if noise is not None else None
        out["input_noise_seed"] = getattr(planner, "noise_seed", None)
    return out


def run_suite_cli(args, planners: list[Planner]) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    planners = [WorldExpert() if p.name == "expert_replay" else p for p in planners]
    specs = cli_specs(args, out / "maps")
    report.write_json(out / "suite.json", [asdict(s) for s in specs])
    res = run_specs(specs, planners, out / "maps",
                    progress=lambda line: print(line, file=sys.stderr, flush=True))
    report.write_json(out / "closedloop.json", res)
    flat = {name: r["summary"] for name, r in res.items()}
    table = report.markdown_table(flat, CLOSED_LOOP_COLUMNS)
    fam_rows = {name: {f: (s["multi_ability"][f]["success_rate"]) for f in FAMILIES}
                for name, s in flat.items()}
    fam_table = report.markdown_table(fam_rows, [(f, f, 1) for f in FAMILIES])
    reasons = "".join(
        f"\n## Why {name}'s model did not drive (plans per kind of reason)\n\n"
        + "".join(f"- {n} {k}\n" for k, n in s["planner_reasons"].items())
        for name, s in flat.items() if s.get("planner_reasons"))
    what = f"map {args.map}" if args.map else f"suite {args.suite or 'default'}"
    per_map = ""
    if args.map:  # per map and planner: the summary over that map's routes
        rows = {f"{m} / {name}": s for name, r in res.items() for m, s in r["maps"].items()}
        per_map = ("\n## Per map (map / planner)\n\n"
                   + report.markdown_table(rows, CLOSED_LOOP_COLUMNS[:3]))
    (out / "closedloop.md").write_text(
        f"# Closed loop: {what}, seed {args.seed}\n\n" + table
        + "\n## Multi-Ability (success rate per family, %; - = no route of that family)\n\n"
        + fam_table + per_map + reasons)
    keys = [c[0] for c in CLOSED_LOOP_COLUMNS]
    report.bar_plot(out / "closedloop_metrics.png",
                    {n: {k: (s[k] or 0) / 100 for k in keys} for n, s in flat.items()},
                    keys, "closed-loop metrics (/100)")
    print(table)
    print(fam_table)
    if per_map:
        print(per_map)
    return 0


def cli_specs(args, maps_dir: Path) -> list[RouteSpec]:
    """The routes `sng-eval closedloop` drives: --map (a user map or a folder of them:
    map_suite_specs, --routes per map) or --suite (default 'default'; --routes: the first N)."""
    user_only = [f"--{k.replace('_', '-')}" for k in ("min_route_m", "max_route_m", "families")
                 if getattr(args, k, None) is not None]
    if not args.map:
        if user_only:
            raise ValueError(f"{', '.join(user_only)}: only with --map (the suites' routes "
                             "are fixed)")
        return suite_specs(args.suite or "default", args.seed, args.routes)
    if args.suite:
        raise ValueError(f"--suite {args.suite} and --map {args.map}: give one of them")
    fams = (check_families([f.strip() for f in args.families.split(",") if f.strip()],
                           "--families") if args.families is not None else None)
    return map_suite_specs(
        args.map, maps_dir, args.seed, args.routes,
        USER_MIN_ROUTE_M if args.min_route_m is None else args.min_route_m,
        USER_MAX_ROUTE_M if args.max_route_m is None else args.max_route_m, fams)
