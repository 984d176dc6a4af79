"""Planner variants: the forward contract, entry checks, and the navigation switch."""

from __future__ import annotations

import pytest
import torch

from sng.models import (
    INPUT_NAMES,
    ModelConfig,
    build_model,
    check_inputs,
    input_names,
    input_spec,
    preset,
)
from sng.models.config import ARCHS, NAVIGATIONS
from sng.models.layers import merge_tokens
from sng.training.export import example_inputs


def small(arch: str = "sng_vla", navigation: str = "path_tbt", **kw: object) -> ModelConfig:
    return preset("tiny", arch=arch, navigation=navigation,
                  vision={"num_layers": 1}, decoder={"num_layers": 1}, **kw)


VARIANTS = [(a, n) for a in ARCHS for n in NAVIGATIONS
            if a != "ego_mlp" or n in ("none", "command")]


@pytest.mark.parametrize("navigation", ["tbt", "path", "path_tbt"])
def test_ego_mlp_rejects_navigation_it_cannot_read(navigation: str) -> None:
    with pytest.raises(ValueError, match="ego-status MLP reads none"):
        small("ego_mlp", navigation)


@pytest.mark.parametrize("arch,navigation", VARIANTS)
def test_every_variant_maps_inputs_to_8_poses(arch: str, navigation: str) -> None:
    cfg = small(arch, navigation)
    model = build_model(cfg).eval()
    for batch in (1, 3):
        out = model(**example_inputs(cfg, batch, seed=batch))
        assert out.shape == (batch, 8, 3) and out.dtype == torch.float32
        assert torch.isfinite(out).all()


def test_tiny_preset_is_at_most_10m_parameters() -> None:
    model = build_model(preset("tiny"))
    assert sum(p.numel() for p in model.parameters()) <= 10_000_000


def _changes(model: torch.nn.Module, cfg: ModelConfig, name: str) -> bool:
    """Whether replacing input ``name`` changes the plan."""
    a = example_inputs(cfg, 2, seed=0)
    b = dict(a)
    other = example_inputs(cfg, 2, seed=7)[name]
    if name == "command":
        other = (a["command"] + 1) % 3
    b[name] = other
    with torch.no_grad():
        return not torch.allclose(model(**a), model(**b))


READS = {"none": set(), "command": {"command"}, "tbt": {"tbt_ids"}, "path": {"path"},
         "path_tbt": {"path", "tbt_ids"}}


@pytest.mark.parametrize("arch,navigation", VARIANTS)
def test_navigation_switch_selects_the_inputs_read(arch: str, navigation: str) -> None:
    reads = READS[navigation]
    cfg = small(arch, navigation)
    model = build_model(cfg).eval()
    for name in ("command", "tbt_ids", "path"):
        assert _changes(model, cfg, name) == (name in reads), (arch, navigation, name)
    assert _changes(model, cfg, "ego")
    if arch != "ego_mlp":
        assert _changes(model, cfg, "image")


@pytest.mark.parametrize("override", ["left", "forward", "right"])
def test_fixed_command_override_ignores_the_command_fed(override: str) -> None:
    cfg = small("transfuser", "command", command_override=override)
    model = build_model(cfg).eval()
    assert not _changes(model, cfg, "command")


def test_state_dropout_is_random_in_training_only() -> None:
    cfg = small()
    model = build_model(cfg)
    x = example_inputs(cfg, 4, seed=0)
    model.train()
    torch.manual_seed(0)
    a = model(**x)
    torch.manual_seed(1)
    assert not torch.allclose(a, model(**x))
    model.eval()
    with torch.no_grad():
        assert torch.equal(model(**x), model(**x))


def _bad(cfg: ModelConfig, name: str, value: object) -> dict:
    x = example_inputs(cfg, 2, seed=0)
    x[name] = value
    return x


CFG = small()
BAD_INPUTS = [
    ("path", torch.zeros(2, 5, 2), "input path: expected shape"),
    ("path", torch.full((2, 4, 2), float("nan")), "input path: contains NaN"),
    ("ego", torch.tensor([[1.0, float("inf"), 0, 0]] * 2), "input ego: contains NaN"),
    ("ego", torch.zeros(2, 3), "input ego: expected shape"),
    ("image", torch.zeros(2, 3, 32, 32), "input image: expected shape"),
    ("image", torch.zeros(3, 64, 128), "input image: expected 4 dims"),
    ("command", torch.tensor([0, 4]), "input command: values outside"),
    ("command", torch.tensor([0.0, 1.0]), "input command: expected int64"),
    ("command", torch.tensor([0, 1, 2]), "input command: batch 3"),
    ("tbt_ids", torch.full((2, 32), 10_000), "input tbt_ids: ids outside"),
    ("tbt_ids", torch.zeros(2, 40, dtype=torch.int64), "input tbt_ids: length 40"),
    ("tbt_mask", torch.ones(2, 32), "input tbt_mask: expected bool"),
    ("tbt_mask", torch.ones(2, 31, dtype=torch.bool), "input tbt_mask: shape"),
    ("path_mask", [1.0, 1.0], "input path_mask: expected a torch.Tensor"),
]


@pytest.mark.parametrize("name,value,message", BAD_INPUTS)
def test_bad_input_raises_value_error_naming_it(name: str, value: object, message: str) -> None:
    model = build_model(CFG).eval()
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        model(**_bad(CFG, name, value))


def test_empty_batch_is_rejected() -> None:
    x = {k: v[:0] for k, v in example_inputs(CFG, 2, seed=0).items()}
    with pytest.raises(ValueError, match="is 0"):
        check_inputs(CFG, x)
    assert set(x) == set(INPUT_NAMES)


@pytest.mark.parametrize("field,value", [
    ("arch", "diffusion"), ("navigation", "gps"), ("command_override", "up"),
    ("num_path_points", 0), ("path_spacing_m", float("nan")), ("state_dropout", 1.0),
    ("output_scale", (1.0, 0.0, 1.0))])
def test_bad_config_names_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=f"ModelConfig.{field}="):
        preset("tiny", **{field: value})


def test_config_round_trips_through_dict() -> None:
    cfg = preset("tiny", navigation="command", vision={"num_layers": 2})
    assert ModelConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="unknown fields"):
        ModelConfig.from_dict({**cfg.to_dict(), "colour": 1})


@pytest.mark.parametrize("grid,factor,tokens", [((4, 8), 2, 8), ((3, 3), 2, 4), ((1, 1), 2, 1),
                                               ((4, 8), 1, 32), ((27, 27), 2, 196)])
def test_token_merge_counts(grid: tuple, factor: int, tokens: int) -> None:
    x = torch.arange(grid[0] * grid[1] * 2, dtype=torch.float32).view(1, -1, 2)
    y = merge_tokens(x, grid, factor)
    assert y.shape == (1, tokens, 2 * factor * factor)
    # every original token value appears once (padding adds zeros only)
    assert torch.equal(torch.sort(y[y != 0]).values, torch.sort(x[x != 0]).values)


def test_lm_head_is_tied_to_embeddings() -> None:
    model = build_model(small())
    h = torch.randn(1, 3, model.cfg.decoder.hidden_size)
    logits = model.decoder.lm_logits(h)
    assert logits.shape == (1, 3, model.cfg.decoder.vocab_size)
    assert torch.allclose(logits, h @ model.decoder.embed_tokens.weight.T, atol=1e-5)


@pytest.mark.slow
def test_paper_preset_builds_and_runs_one_forward_pass() -> None:
    cfg = preset("paper")
    model = build_model(cfg).eval()
    with torch.no_grad():
        out = model(**example_inputs(cfg, 1, seed=0))
    assert out.shape == (1, 8, 3) and torch.isfinite(out).all()


@pytest.mark.parametrize("arch", ["sng_vla", "transfuser"])
def test_narrow_camera_is_an_input_of_its_own_that_the_plan_reads(arch: str) -> None:
    cfg = small(arch, "path_tbt", cameras=["front", "front_narrow"])
    assert input_names(cfg) == (*INPUT_NAMES, "image_front_narrow")
    assert [i["name"] for i in input_spec(cfg)["inputs"]][-1] == "image_front_narrow"
    model = build_model(cfg).eval()
    x = example_inputs(cfg, 2, seed=0)
    out = model(**x)
    assert out.shape == (2, 8, 3)
    other = dict(x, image_front_narrow=torch.randn_like(x["image_front_narrow"]))
    assert not torch.allclose(model(**other), out)      # the narrow image reaches the plan
    with pytest.raises(ValueError, match="image_front_narrow: missing"):
        model(**{k: v for k, v in x.items() if k != "image_front_narrow"})


def test_narrow_camera_input_is_refused_by_a_front_only_model() -> None:
    cfg = small()
    x = example_inputs(cfg, 1, seed=0)
    with pytest.raises(ValueError, match="image_front_narrow: given"):
        build_model(cfg)(**x, image_front_narrow=x["image"])


@pytest.mark.parametrize("cameras", [[], ["front_narrow"], ["front", "front"], ["front", "rear"]])
def test_bad_camera_lists_are_named(cameras: list) -> None:
    with pytest.raises(ValueError, match="ModelConfig.cameras"):
        small(cameras=cameras)


@pytest.mark.parametrize("cameras", [["front"], ["front", "front_narrow"]])
def test_light_input_is_the_last_input_and_the_plan_reads_it(cameras: list) -> None:
    cfg = small("sng_vla", "path_tbt", cameras=cameras, lights=True)
    assert input_names(cfg)[-1] == "lights"
    spec = input_spec(cfg)["inputs"][-1]
    assert spec["name"] == "lights" and spec["shape"] == ["B", 4]
    model = build_model(cfg).eval()
    # the light encoder's last layer starts at zero: a fresh model ignores the channels ...
    assert not _changes(model, cfg, "lights")
    torch.nn.init.normal_(model.light_encoder[2].weight)
    # ... and reads them once trained
    assert _changes(model, cfg, "lights")


def test_light_input_missing_given_or_out_of_range_is_named() -> None:
    cfg = small("sng_vla", "path_tbt", lights=True)
    x = example_inputs(cfg, 2, seed=0)
    model = build_model(cfg)
    with pytest.raises(ValueError, match="lights: missing"):
        model(**{k: v for k, v in x.items() if k != "lights"})
    with pytest.raises(ValueError, match=r"lights: values outside \[0, 1\]"):
        model(**dict(x, lights=x["lights"] + 2.0))
    with pytest.raises(ValueError, match="lights: contains NaN"):
        model(**dict(x, lights=torch.full_like(x["lights"], float("nan"))))
    plain = small("sng_vla", "path_tbt")
    with pytest.raises(ValueError, match="lights: given"):
        build_model(plain)(**example_inputs(plain, 2, seed=0), lights=x["lights"])


@pytest.mark.parametrize("field,value", [("arch", "transfuser"), ("qa", True)])
def test_light_input_is_refused_where_it_is_not_built(field: str, value: object) -> None:
    with pytest.raises(ValueError, match="ModelConfig.lights"):
        preset("tiny", lights=True, **{field: value})
