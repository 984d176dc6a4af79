"""python/reproduce.py: ablation configs, run identity, intervals, the frozen encoder, resume, and
the smoke budget of every table end to end (CI runs it; the full budget is a README command)."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import torch

import sng
from sng.eval.bootstrap import ClusterBootstrap
from sng.experiments import cli, frozen, runs, specs, tables
from sng.experiments.stats import SeedClusterBootstrap
from sng.training.config import load_config

PY = sng.REPO_ROOT / "python"


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


# ---- configs and specs ---------------------------------------------------------------------------

@pytest.mark.parametrize("stem", sorted(specs.ABLATION_BASES))
def test_ablation_config_differs_from_its_base_only_where_allowed(stem: str) -> None:
    base, allowed = specs.ABLATION_BASES[stem]
    a = _flat(load_config(PY / "configs" / "ablations" / f"{stem}.yaml"))
    b = _flat(load_config(PY / base))
    changed = {k for k in a.keys() | b.keys() if a.get(k) != b.get(k)}
    assert changed - set(allowed) - set(specs.COSMETIC_KEYS) == set(), stem
    assert a["model.name"] == stem


def test_sng_ablation_rows_are_the_papers_nine() -> None:
    rows = specs.table_spec("sng").rows
    assert [r.label.split()[0] for r in rows] == [str(i) for i in range(9)]
    nav = []
    for r in rows:
        m = load_config(PY / r.recipe.config)["model"]
        nav.append((m["navigation"], m.get("num_path_points", 4), m.get("path_spacing_m", 10.0)))
    assert nav == [("none", 4, 10.0), ("command", 4, 10.0), ("tbt", 4, 10.0),
                   ("path", 2, 20.0), ("path_tbt", 2, 20.0), ("path", 4, 10.0),
                   ("path_tbt", 4, 10.0), ("path", 8, 5.0), ("path_tbt", 8, 5.0)]
    assert [r.paper["pdms"] for r in rows] == [85.9, 86.1, 86.4, 86.4, 87.6, 87.7, 88.2,
                                              87.2, 87.6]


def test_unknown_table_and_budget_are_clear_errors() -> None:
    with pytest.raises(ValueError, match="unknown table 'x'"):
        specs.table_spec("x")
    with pytest.raises(ValueError, match="unknown budget 'huge'"):
        specs.budget("huge")


# ---- run identity --------------------------------------------------------------------------------

def _dataset(tmp_path: Path, text: str = '{"shards": []}') -> Path:
    root = tmp_path / "data"
    root.mkdir(exist_ok=True)
    (root / "manifest.json").write_text(text)
    return root


def test_run_key_ignores_what_changes_no_weight(tmp_path: Path) -> None:
    root = _dataset(tmp_path)
    r = specs.TRANSFUSER_COMMAND
    base = runs.make_run(r, 0, [f"data.root={root}"], tmp_path)
    same = runs.make_run(r, 0, [f"data.root={root}", "data.num_workers=0",
                                "train.progress=false", "train.checkpoint_every=7"],
                         tmp_path / "elsewhere")
    assert same.key == base.key
    assert runs.make_run(r, 1, [f"data.root={root}"], tmp_path).key != base.key
    assert runs.make_run(r, 0, [f"data.root={root}", "train.epochs=2"], tmp_path).key != base.key
    enc = runs.make_run(specs.SNG_VLA, 0, [f"data.root={root}"], tmp_path)
    assert runs.make_run(r, 0, [f"data.root={root}"], tmp_path, enc).key != base.key
    (root / "manifest.json").write_text('{"shards": [1]}')        # another dataset
    assert runs.make_run(r, 0, [f"data.root={root}"], tmp_path).key != base.key
    assert base.dir.name.startswith("transfuser_command-s0-")
    assert base.cfg["train"]["resume"] == "auto"


def test_run_without_dataset_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no manifest.json"):
        runs.make_run(specs.EGO_MLP, 0, [f"data.root={tmp_path}"], tmp_path)


# ---- intervals -----------------------------------------------------------------------------------

def _parts(rng, n: int, shift: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    return rng.random(n) + shift, np.ones(n)


def test_one_seed_is_the_cluster_bootstrap() -> None:
    rng = np.random.default_rng(0)
    clusters = np.repeat(np.arange(20), 5)
    p = _parts(rng, 100)
    ours = SeedClusterBootstrap(clusters, 500).estimate([p])
    ref = ClusterBootstrap(clusters, 500).estimate([p])
    assert ours["value"] == pytest.approx(ref["value"])
    assert ours["ci"] == pytest.approx(ref["ci"])


def test_seed_spread_widens_the_interval() -> None:
    rng = np.random.default_rng(1)
    clusters = np.repeat(np.arange(30), 4)
    p = _parts(rng, 120)
    boot = SeedClusterBootstrap(clusters, 1000)
    same = boot.estimate([p, p, p])
    apart = boot.estimate([p, (p[0] + 0.3, p[1]), (p[0] - 0.3, p[1])])
    assert same["ci"] == pytest.approx(boot.estimate([p])["ci"])    # no seed spread
    assert apart["value"] == pytest.approx(same["value"])
    assert apart["ci"][1] - apart["ci"][0] > 2 * (same["ci"][1] - same["ci"][0])
    assert apart["seed_sd"] == pytest.approx(0.3)


def test_paired_difference_and_mean_of_statistics() -> None:
    rng = np.random.default_rng(2)
    clusters = np.repeat(np.arange(25), 4)
    a, b = _parts(rng, 100), _parts(rng, 100, 0.5)
    boot = SeedClusterBootstrap(clusters, 1000)
    zero = boot.difference([a, a], [a, a])
    assert zero["difference"] == 0 and zero["ci"] == [0, 0] and not zero["excludes_zero"]
    d = boot.difference([b], [a])
    assert d["difference"] == pytest.approx(0.5 + b[0].mean() - 0.5 - a[0].mean())
    assert d["excludes_zero"] and d["ci"][0] > 0
    with pytest.raises(ValueError, match="pairs need equal counts"):
        boot.difference([a, a], [a])
    # a statistic without data (den 0) is left out of the mean of statistics
    empty = (np.zeros(100), np.zeros(100))
    m = boot.mean_of([[a], [b], [empty]])
    assert m["value"] == pytest.approx((a[0].mean() + b[0].mean()) / 2)
    assert m["n"] == 2


# ---- the frozen encoder's token lookup -----------------------------------------------------------

def test_token_lookup_reads_the_cache_in_training_and_checks_it(tmp_path: Path) -> None:
    from sng.models.config import VisionConfig
    from sng.models.layers import SiglipVision

    torch.manual_seed(0)
    tower = SiglipVision(VisionConfig())
    images = torch.randn(6, 3, 64, 128)
    with torch.no_grad():
        tokens = tower(images).numpy()
    np.save(tmp_path / "tokens_image.npy", tokens)
    lookup = frozen.TokenLookup(tower, tmp_path, ["image"])
    tower.forward = lookup
    tower.train()
    lookup.set_batch(torch.tensor([4, 1]))
    got = tower(images[[4, 1]])                     # first step: checked against the tower
    assert torch.equal(got, torch.from_numpy(tokens[[4, 1]]))
    tower.eval()                                    # validation runs the tower itself
    assert torch.allclose(tower(images[:2]), torch.from_numpy(tokens[:2]), atol=1e-5)
    tower.train()
    bad = frozen.TokenLookup(tower, tmp_path, ["image"])
    tower.forward = bad
    bad.set_batch(torch.tensor([0, 1]))            # positions that are not these images
    with pytest.raises(RuntimeError, match="cached tokens of camera input 0 differ"):
        tower(images[[4, 1]])


# ---- the smoke budget, end to end ----------------------------------------------------------------

FAST_TABLES = (("command", 1), ("main", 1))   # sng and closed_loop: the slow test


def _smoke_args(work: Path) -> list[str]:
    return ["--budget", "smoke", "--work", str(work), "--results", str(work / "results"),
            "--docs", str(work / "tables.md")]


def _check_smoke_table(name: str, table: dict, results: Path) -> None:
    assert tables.check_cells(table) == [], name
    spec = specs.table_spec(name)
    assert [r["key"] for r in table["rows"]] == [r.key for r in spec.rows]
    assert table["budget"] == "smoke" and table["findings"] == []
    assert table["data"]["training"][0].startswith("sha256:")
    assert table["meta"]["commit"] and table["scorer"]["code_sha256"]
    for ext in ("md", "png"):
        assert (results / f"{name}.{ext}").stat().st_size > 0
    # reference planners and most learned cells are numbers with an interval (the rest: fewer
    # than min_clusters clusters with data, a planner without navigation input, no data)
    cells = [c for r in table["rows"] if r["measured"] for c in r["cells"].values()]
    with_ci = [c for c in cells if "ci" in c and c["ci"][0] is not None]
    assert len(with_ci) >= 0.7 * len(cells), name
    for r in table["rows"]:
        if r["planner"] == "expert_replay":
            assert all("value" in c for c in r["cells"].values() if c.get("na") !=
                       tables.NA_NO_EDITS), (name, r["cells"])


@pytest.fixture(scope="module")
def smoke(tmp_path_factory) -> dict:
    """The command and main tables at the smoke budget in one work folder (runs shared between
    tables), training in this process (--jobs 1)."""
    work = tmp_path_factory.mktemp("reproduce")
    out = {"work": work, "results": work / "results", "docs": work / "tables.md",
           "status": {}, "wall_s": {}, "common": _smoke_args(work)}
    for name, seeds in FAST_TABLES:
        t0 = time.perf_counter()
        out["status"][name] = cli.main(["--table", name, "--seeds", str(seeds),
                                        *out["common"]])
        out["wall_s"][name] = time.perf_counter() - t0
    out["tables"] = {n: json.loads((out["results"] / f"{n}.json").read_text())
                     for n, _ in FAST_TABLES}
    return out


def test_smoke_tables_have_their_shape_and_numbers(smoke: dict) -> None:
    for name, table in smoke["tables"].items():
        assert smoke["status"][name] == 0, name
        _check_smoke_table(name, table, smoke["results"])
        assert table["meta"]["command"].startswith("python reproduce.py --table " + name)
    page = smoke["docs"].read_text()
    assert page.count("**These are smoke numbers**") == 2
    assert page.count("Not produced yet") == 2 and "--table sng --budget full" in page


def test_smoke_command_table(smoke: dict) -> None:
    t = smoke["tables"]["command"]
    assert t["seeds"] == 1
    by = {r["key"]: r for r in t["rows"]}
    assert [by[k]["command_override"] for k in (
        "transfuser_command", "transfuser_command@random", "transfuser_command@left",
        "transfuser_command@forward", "transfuser_command@right")] == list(
        specs.COMMAND_VARIANTS)
    # the variants of one recipe are exports of the same runs; 'removed' is its own recipe
    assert ({r["key"] for r in by["transfuser_command@left"]["runs"]}
            == {r["key"] for r in by["transfuser_command"]["runs"]})
    assert by["transfuser_none"]["config"] == "configs/ablations/transfuser_none.yaml"
    assert all(by[k]["frozen_vision"] for k in by if k.startswith("sng_vla"))
    assert not any(by[k]["frozen_vision"] for k in by if k.startswith("transfuser"))
    assert {(c["a"], c["b"]) for c in t["comparisons"]} >= {
        ("transfuser_command@random", "transfuser_command"),
        ("sng_vla_tiny_command_none", "sng_vla_tiny_command")}


def test_smoke_main_table(smoke: dict) -> None:
    t = smoke["tables"]["main"]
    main = {r["key"]: r for r in t["rows"]}
    assert {(c["a"], c["b"]) for c in t["comparisons"]} == {
        ("sng_vla_tiny", "transfuser_command"), ("transfuser_sng", "transfuser_command"),
        ("sng_vla_tiny", "transfuser_sng")}
    assert len(main["pdm_closed"]["runs"]) == 0
    expert = main["expert_replay"]["cells"]
    assert expert["l2_avg"]["value"] == 0.0 and expert["wrong_branch_rate"]["value"] == 0.0
    assert main["pdm_closed"]["cells"]["responsiveness/mirror/follows"] == {
        "na": tables.NA_NO_EDITS}
    paper = next(r for r in t["rows"] if not r["measured"])
    assert "not measured" in paper["note"] and "not measured" in (
        smoke["results"] / "main.md").read_text()
    # the main table reuses the command table's runs (same recipe, seed, data, budget)
    cmd = {r["key"]: r for r in smoke["tables"]["command"]["rows"]}
    assert main["transfuser_command"]["runs"] == cmd["transfuser_command"]["runs"]


@pytest.mark.slow
def test_smoke_budget_every_table(tmp_path: Path) -> None:
    """What CI runs: python reproduce.py --table all --budget smoke (20 training runs; about
    10 minutes on a loaded 2-core machine)."""
    assert cli.main(["--table", "all", *_smoke_args(tmp_path)]) == 0
    results = tmp_path / "results"
    got = {n: json.loads((results / f"{n}.json").read_text()) for n in specs.TABLES}
    for name, table in got.items():
        _check_smoke_table(name, table, results)
    assert "Not produced yet" not in (tmp_path / "tables.md").read_text()
    # two training seeds in the smoke command table: a value per seed, paired differences
    tc = {r["key"]: r for r in got["command"]["rows"]}["transfuser_command"]
    assert got["command"]["seeds"] == 2 and [r["seed"] for r in tc["runs"]] == [0, 1]
    pdms = tc["cells"]["pdms"]
    assert len(pdms["per_seed"]) == 2 and pdms["value"] == pytest.approx(np.mean(
        pdms["per_seed"]))
    main = {r["key"]: r for r in got["main"]["rows"]}
    cl = {r["key"]: r for r in got["closed_loop"]["rows"]}
    assert cl["sng_vla_tiny"]["label"].endswith("(C++ node)")
    # the closed loop reuses the main table's runs
    assert cl["sng_vla_tiny"]["runs"][0]["key"] == main["sng_vla_tiny"]["runs"][0]["key"]
    routes = got["closed_loop"]["data"]["closed_loop"]["routes"]
    assert routes == [r.name for r in specs.SMOKE.routes]
    assert all("value" in cl["expert_replay"]["cells"][k]
               for k in ("driving_score", "success_rate", "multi_ability_mean"))


def test_smoke_frozen_runs_keep_the_encoders_vision_tower(smoke: dict) -> None:
    table = smoke["tables"]["command"]
    encoder = table["encoder"]
    assert encoder["config"] == specs.ENCODER.config and encoder["seed"] == 0
    want = frozen.encoder_weights(Path(encoder["dir"]) / "last.pt")
    rows = [r for r in table["rows"] if r["frozen_vision"]]
    assert {r["recipe"] for r in rows} == {"sng_vla_tiny_command", "sng_vla_tiny_command_none"}
    for row in rows:
        for run in row["runs"]:
            assert run["frozen_vision_from"] == encoder["key"]
            got = frozen.encoder_weights(Path(run["dir"]) / "last.pt")
            assert all(torch.equal(got[k], want[k]) for k in want), row["key"]
            assert (Path(run["dir"]) / "export" / f"{row['command_override']}.pt").is_file()


def test_smoke_rerun_reuses_runs_and_rows(smoke: dict) -> None:
    work = smoke["work"]
    before = sorted(p.name for p in (work / "runs").iterdir())
    t0 = time.perf_counter()
    assert cli.main(["--table", "main", *smoke["common"]]) == 0
    assert sorted(p.name for p in (work / "runs").iterdir()) == before
    again = json.loads((smoke["results"] / "main.json").read_text())
    assert [r["cells"] for r in again["rows"]] == [r["cells"] for r in
                                                  smoke["tables"]["main"]["rows"]]
    assert time.perf_counter() - t0 < smoke["wall_s"]["main"]


def _stop_run(work: Path, seed: int) -> runs.Run:
    data = next((work / "data").glob("smoke-*"))
    over = [*specs.SMOKE.train_overrides, f"data.root={data}", "train.max_steps=12",
            "train.epochs=3", "train.patience=0", "train.checkpoint_every=1"]
    return runs.make_run(specs.EGO_MLP, seed, over, work)


def _assert_resumed(run: runs.Run) -> None:
    assert run.done and run.result()["step"] == 12 and run.result()["attempts"] == 2
    assert "[train] resumed" in (run.dir / "train.log").read_text()


def test_stopped_run_continues_from_its_checkpoint(smoke: dict) -> None:
    """In this process (--jobs 1): a SIGTERM stops the run with a checkpoint and no done.json,
    the call fails naming it, and the next call resumes it (trainer resume)."""
    import threading

    run = _stop_run(smoke["work"], 5)
    ctx = tables.Context(smoke["work"], specs.SMOKE, None, [], 1, lambda _: None)

    def kill_after_checkpoint() -> None:
        deadline = time.monotonic() + 120
        while not (run.dir / "last.pt").is_file() and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGTERM)     # caught by the trainer (main thread)

    killer = threading.Thread(target=kill_after_checkpoint)
    killer.start()
    with pytest.raises(RuntimeError, match="stopped .exit status 143. before its end"):
        tables.train_missing([run], ctx)
    killer.join()
    assert not run.done and (run.dir / "last.pt").is_file()
    tables.train_missing([run], ctx)
    _assert_resumed(run)


@pytest.mark.slow
def test_stopped_subprocess_run_continues_from_its_checkpoint(smoke: dict) -> None:
    """The same through a training subprocess (--jobs > 1)."""
    run = _stop_run(smoke["work"], 6)
    proc = runs.start_training(run)
    deadline = time.monotonic() + 120
    while not (run.dir / "last.pt").is_file() and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(60) == 143 and not run.done
    tables.train_missing([run], tables.Context(smoke["work"], specs.SMOKE, None, [], 2,
                                               lambda _: None))
    _assert_resumed(run)
