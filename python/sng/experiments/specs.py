"""What each table holds and what each budget spends (data only: no training or evaluation here).

A table is a list of rows; a row is a learned recipe (a training config under python/configs,
trained once per seed and exported, possibly with a command override) or a reference planner.
Paper values are the SNG-VLA paper's published numbers (PDMS on NAVSIM navtest; Bench2Drive
closed loop).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sng

PYTHON_DIR = sng.REPO_ROOT / "python"
TABLES = ("command", "sng", "main", "closed_loop")
BUDGETS = ("smoke", "full")
REFERENCE_PLANNERS = ("expert_replay", "pdm_closed", "constant_velocity")
# the ModelConfig.command_override values of the command ablation (export time)
COMMAND_VARIANTS = ("as_given", "random", "left", "forward", "right")


@dataclass(frozen=True)
class Recipe:
    """A training config (path relative to python/), trained once per seed."""
    name: str                      # file stem, run folder prefix
    config: str                    # e.g. configs/transfuser_command.yaml
    frozen_vision: bool = False    # with the shortcut on: vision tower frozen from the encoder


@dataclass(frozen=True)
class Row:
    label: str                     # the table's first column
    recipe: Recipe | None = None   # a learned planner ...
    planner: str = ""              # ... or a reference planner (REFERENCE_PLANNERS)
    command_override: str = "as_given"   # export-time command ablation (COMMAND_VARIANTS)
    group: str = ""                # block of rows (command table: the planner)
    paper: dict[str, float] = field(default_factory=dict)   # paper's value per column key
    measured: bool = True          # False: a row the table names but cannot measure here
    note: str = ""                 # why not measured / how trained

    @property
    def key(self) -> str:
        """Unique id of the row within its table."""
        base = self.recipe.name if self.recipe else (self.planner or self.label)
        return base if self.command_override == "as_given" else f"{base}@{self.command_override}"


@dataclass(frozen=True)
class Column:
    key: str
    head: str
    scale: float = 100.0           # shown value = scale x stored value
    digits: int = 1
    source: str = "openloop"       # openloop | junctions | closed_loop


def _recipe(name: str, config: str, frozen: bool = False) -> Recipe:
    return Recipe(name, config, frozen)


TRANSFUSER_COMMAND = _recipe("transfuser_command", "configs/transfuser_command.yaml")
TRANSFUSER_NONE = _recipe("transfuser_none", "configs/ablations/transfuser_none.yaml")
SNG_VLA_COMMAND = _recipe("sng_vla_tiny_command", "configs/sng_vla_tiny_command.yaml", True)
SNG_VLA_COMMAND_NONE = _recipe("sng_vla_tiny_command_none",
                               "configs/ablations/sng_vla_tiny_command_none.yaml", True)
TRANSFUSER_SNG = _recipe("transfuser_sng", "configs/transfuser_sng.yaml")
EGO_MLP = _recipe("ego_mlp", "configs/ego_mlp.yaml")
SNG_VLA = _recipe("sng_vla_tiny", "configs/sng_vla_tiny.yaml")
# The run whose vision tower the frozen-encoder rows share: the headline SNG-VLA, seed 0,
# trained at the budget's main-table length (it is also the main table's SNG-VLA row).
ENCODER = SNG_VLA
ENCODER_SEED = 0

# SNG ablation IDs 0-8 (the SNG-VLA paper's ablation table): (file stem, label, paper PDMS)
SNG_ABLATION = (
    ("sng_0_none", "0 none", 85.9),
    ("sng_1_command", "1 command", 86.1),
    ("sng_2_tbt", "2 TBT only", 86.4),
    ("sng_3_path2x20", "3 path 2 x 20 m", 86.4),
    ("sng_4_path2x20_tbt", "4 path 2 x 20 m + TBT", 87.6),
    ("sng_5_path4x10", "5 path 4 x 10 m", 87.7),
    ("sng_6_path4x10_tbt", "6 path 4 x 10 m + TBT", 88.2),
    ("sng_7_path8x5", "7 path 8 x 5 m", 87.2),
    ("sng_8_path8x5_tbt", "8 path 8 x 5 m + TBT", 87.6),
)
# The keys each ablation config may change relative to its base config (tests hold them to it).
ABLATION_BASES = {
    "transfuser_none": ("configs/transfuser_command.yaml", ("model.navigation",)),
    "sng_vla_tiny_command_none": ("configs/sng_vla_tiny_command.yaml", ("model.navigation",)),
    **{stem: ("configs/sng_vla_tiny.yaml", ("model.navigation", "model.num_path_points",
                                            "model.path_spacing_m", "data.nav_dropout"))
       for stem, _, _ in SNG_ABLATION},
}
COSMETIC_KEYS = ("model.name", "train.out_dir")   # never part of a run's identity

# the paper's command ablation (Transfuser on navtest, PDMS)
PAPER_COMMAND = {"as_given": 84.0, "random": 84.7, "left": 84.3, "forward": 84.2,
                 "right": 84.4, "removed": 84.4}
VARIANT_LABEL = {"as_given": "command as given", "random": "random (seeded)",
                 "left": "fixed left", "forward": "fixed forward", "right": "fixed right",
                 "removed": "removed (trained with none)"}

NAV_COLUMNS = (
    Column("wrong_branch_rate", "wrong branch", source="junctions"),
    Column("responsiveness/mirror/follows", "responsiveness", source="junctions"),
)
PDM_COLUMNS = (
    Column("pdms", "PDMS"), Column("nc", "NC"), Column("dac", "DAC"), Column("ttc", "TTC"),
    Column("c", "C"), Column("ep", "EP"),
)
MAIN_COLUMNS = (*PDM_COLUMNS, Column("l2_avg", "L2 [m]", 1.0, 2),
                Column("success_rate", "junction success", source="junctions"), *NAV_COLUMNS)
FAMILIES = ("merging", "overtaking", "emergency_brake", "give_way", "traffic_signs")
CLOSED_LOOP_COLUMNS = (
    Column("driving_score", "DS", source="closed_loop"),
    Column("success_rate", "SR", source="closed_loop"),
    Column("efficiency", "Efficiency", source="closed_loop"),
    Column("comfortness", "Comfortness", source="closed_loop"),
    *(Column(f"multi_ability/{f}", f, source="closed_loop") for f in FAMILIES),
    Column("multi_ability_mean", "Multi-Ability mean", source="closed_loop"),
)


def command_rows() -> list[Row]:
    rows = []
    for group, recipe, removed, paper in (
            ("Transfuser + command", TRANSFUSER_COMMAND, TRANSFUSER_NONE, PAPER_COMMAND),
            ("SNG-VLA fed the command", SNG_VLA_COMMAND, SNG_VLA_COMMAND_NONE, {})):
        for v in COMMAND_VARIANTS:
            rows.append(Row(VARIANT_LABEL[v], recipe, command_override=v, group=group,
                            paper={"pdms": paper[v]} if paper else {}))
        rows.append(Row(VARIANT_LABEL["removed"], removed, group=group,
                        paper={"pdms": paper["removed"]} if paper else {}))
    return rows


def sng_rows() -> list[Row]:
    return [Row(label, _recipe(stem, f"configs/ablations/{stem}.yaml", True),
                paper={"pdms": pdms}) for stem, label, pdms in SNG_ABLATION]


PAPER_SIZE_NOTE = ("not measured: no GPU machine was lent to this task (paper: Qwen2.5-0.5B + "
                   "SigLIP-So400M, 159.6 ms a plan on an RTX A6000)")


def main_rows() -> list[Row]:
    return [
        Row("expert replay", planner="expert_replay", paper={"pdms": 94.8}),
        Row("PDM-Closed (reference)", planner="pdm_closed"),
        Row("constant velocity", planner="constant_velocity"),
        Row("ego MLP + command", EGO_MLP),
        Row("Transfuser + command", TRANSFUSER_COMMAND, paper={"pdms": 84.0}),
        Row("Transfuser + SNG", TRANSFUSER_SNG, paper={"pdms": 85.5}),
        Row("SNG-VLA (tiny)", SNG_VLA, paper={"pdms": 88.24}),
        Row("SNG-VLA (paper size)", measured=False, note=PAPER_SIZE_NOTE,
            paper={"pdms": 88.24}),
    ]


def closed_loop_rows() -> list[Row]:
    learned = [r for r in main_rows() if r.recipe is not None]
    paper = {"driving_score": 67.17, "success_rate": 35.90, "efficiency": 158.58,
             "comfortness": 22.30, "multi_ability_mean": 38.1}
    return ([Row("expert (world)", planner="expert_replay"),
             Row("PDM-Closed (reference)", planner="pdm_closed"),
             Row("constant velocity", planner="constant_velocity")]
            + [Row(r.label + " (C++ node)", r.recipe,
                   paper=paper if r.recipe is SNG_VLA else {}) for r in learned]
            + [Row("SNG-VLA (paper size)", measured=False, note=PAPER_SIZE_NOTE, paper=paper)])


@dataclass(frozen=True)
class TableSpec:
    name: str
    title: str
    rows: tuple[Row, ...]
    columns: tuple[Column, ...]
    default_seeds: int
    paper_ref: str                 # where the paper's numbers come from


def table_spec(name: str) -> TableSpec:
    if name == "command":
        return TableSpec(name, "Command ablation (paper Table 1)", tuple(command_rows()),
                         (*PDM_COLUMNS, *NAV_COLUMNS), 3,
                         "SNG-VLA paper: Transfuser on NAVSIM navtest")
    if name == "sng":
        return TableSpec(name, "SNG ablation, IDs 0-8", tuple(sng_rows()),
                         (*PDM_COLUMNS, *NAV_COLUMNS), 3,
                         "SNG-VLA paper: SNG-VLA on NAVSIM navtest")
    if name == "main":
        return TableSpec(name, "Every planner, open loop and junction benchmark",
                         tuple(main_rows()), MAIN_COLUMNS, 1,
                         "SNG-VLA paper: NAVSIM navtest")
    if name == "closed_loop":
        return TableSpec(name, "Closed loop (Bench2Drive style)", tuple(closed_loop_rows()),
                         CLOSED_LOOP_COLUMNS, 1, "SNG-VLA paper: Bench2Drive")
    raise ValueError(f"--table: unknown table {name!r}; known: {', '.join(TABLES)}")


# ---- budgets -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SmokeRoute:
    """A closed-loop route of the default suite, cut short for the smoke budget."""
    name: str
    max_duration_s: float


@dataclass(frozen=True)
class Budget:
    name: str
    # training overrides applied to every learned run (key=value, sng.training.config)
    train_overrides: tuple[str, ...] = ()
    # train.epochs cap per table for its ablation runs (absent: the config's own cap)
    epochs: dict[str, int] = field(default_factory=dict)
    frozen_vision: bool = True         # recipes marked frozen_vision share the frozen encoder
    openloop_limit: int | None = None  # open-loop test samples, spread evenly (None: all)
    junction_limit: int | None = None  # junction benchmark samples (None: all)
    resamples: int = 2000              # bootstrap replicates
    min_clusters: int = 5              # fewer clusters with data: no interval
    suite: str = "default"             # closed-loop route suite (sng.eval.closed_loop)
    routes: tuple[SmokeRoute, ...] = ()   # instead of the suite: these routes, cut short
    generate_data: bool = False        # make a tiny dataset (train, test and benchmark at once)
    # training seeds per table when --seeds is not given (absent: the table's default_seeds)
    seeds: dict[str, int] = field(default_factory=dict)


SMOKE = Budget(
    "smoke",
    train_overrides=("train.epochs=1", "train.max_steps=2", "train.batch_size=4",
                     "data.max_train_samples=16", "data.max_val_samples=8",
                     "data.num_workers=0", "data.val_filter=all", "train.checkpoint_every=0",
                     "train.progress=false", "train.log_every=1"),
    openloop_limit=8, junction_limit=16, resamples=200, min_clusters=2,
    # at least two routes of each family (an interval needs two clusters): both staged
    # overtaking and emergency-brake routes, a roundabout town (give way, merging) and a
    # highway (merging); traffic signs on most of them; each cut after 3 s
    routes=tuple(SmokeRoute(name, 3.0) for name in (
        "overtaking_grid0_r1", "overtaking_grid0_r2", "brake_grid0_r1", "brake_grid1_r2",
        "roundabout2_r1", "highway0_r1")),
    generate_data=True,
    # two seeds in the command table: the seed level of the intervals runs in CI too
    seeds={"command": 2, "sng": 1, "main": 1, "closed_loop": 1})

FULL = Budget(
    "full",
    train_overrides=("train.progress=false",),
    # the ablation tables train at most this many epochs per run (the measured throughput in
    # README.md: a table must fit 8 hours on this 2-core machine); main / closed_loop use the
    # configs' own caps and early stopping
    epochs={"command": 3, "sng": 2},
)


def budget(name: str) -> Budget:
    if name == "smoke":
        return SMOKE
    if name == "full":
        return FULL
    raise ValueError(f"--budget: unknown budget {name!r}; known: {', '.join(BUDGETS)}")
