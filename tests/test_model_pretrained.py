"""Our Qwen2 decoder and SigLIP tower reproduce Hugging Face's on the same random weights, and
the loader refuses checkpoints that do not fit the model (config, tensors, files, grid)."""

from __future__ import annotations

import json
import re

import pytest
import torch
from safetensors.torch import load_file, save_file

from sng.models import pretrained
from sng.models.config import DecoderConfig, VisionConfig, preset
from sng.models.layers import Qwen2Decoder, SiglipVision
from sng.models.pretrained import load_qwen2, load_siglip

# test-only dependency (the sng modules above do not import it): the module skips without it
transformers = pytest.importorskip("transformers")

QWEN = {"vocab_size": 97, "hidden_size": 64, "intermediate_size": 96, "num_layers": 2,
        "num_heads": 4, "num_kv_heads": 2, "rope_theta": 1e6, "rms_norm_eps": 1e-6}
SIGLIP = {"image_width": 32, "image_height": 32, "patch_size": 8, "hidden_size": 48,
          "intermediate_size": 80, "num_layers": 2, "num_heads": 4}


def hf_qwen2(folder, tied: bool = True, max_shard_size: str = "50GB",
             **changes) -> transformers.Qwen2ForCausalLM:
    """Save a random small Qwen2ForCausalLM whose config equals QWEN except ``changes`` (HF
    names), in shards of at most ``max_shard_size``; returns the HF model."""
    kw = {"vocab_size": 97, "hidden_size": 64, "intermediate_size": 96, "num_hidden_layers": 2,
          "num_attention_heads": 4, "num_key_value_heads": 2, "rope_theta": 1e6,
          "rms_norm_eps": 1e-6, "tie_word_embeddings": tied, "max_position_embeddings": 128,
          "attn_implementation": "eager", **changes}
    hf = transformers.Qwen2ForCausalLM(transformers.Qwen2Config(**kw)).eval()
    hf.save_pretrained(folder, max_shard_size=max_shard_size)
    return hf


def hf_siglip(folder, **changes) -> transformers.SiglipVisionModel:
    kw = {"hidden_size": 48, "intermediate_size": 80, "num_hidden_layers": 2,
          "num_attention_heads": 4, "image_size": 32, "patch_size": 8,
          "attn_implementation": "eager", **changes}
    hf = transformers.SiglipVisionModel(transformers.SiglipVisionConfig(**kw)).eval()
    hf.save_pretrained(folder)
    return hf


def ours_qwen2(**changes) -> Qwen2Decoder:
    return Qwen2Decoder(DecoderConfig(**{**QWEN, **changes})).eval()


def ours_siglip(**changes) -> SiglipVision:
    return SiglipVision(VisionConfig(**{**SIGLIP, **changes})).eval()


def edit_config(folder, **changes) -> None:
    path = folder / "config.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), **changes}))


@pytest.mark.parametrize("tied", [True, False])
def test_qwen2_hidden_states_and_logits_match_transformers(tmp_path, tied) -> None:
    """Tied (Qwen2.5-0.5B) and untied (larger Qwen2.5) LM heads give transformers' logits."""
    torch.manual_seed(0)
    hf = hf_qwen2(tmp_path, tied=tied)
    ours = ours_qwen2(tie_word_embeddings=tied)
    assert load_qwen2(ours, tmp_path) == len(ours.state_dict())
    assert ("lm_head.weight" in ours.state_dict()) == (not tied)
    ids = torch.randint(0, 97, (2, 11))
    with torch.no_grad():
        want = hf.model(input_ids=ids).last_hidden_state
        got = ours(ours.embed_tokens(ids))
        logits_want = hf(input_ids=ids).logits
    assert (got - want).abs().max().item() <= 1e-5
    assert (ours.lm_logits(got) - logits_want).abs().max().item() <= 1e-4


@pytest.mark.parametrize("ckpt_tied,model_tied", [(False, True), (True, False)])
def test_tied_head_mismatch_is_refused(tmp_path, ckpt_tied, model_tied) -> None:
    """An untied head is not dropped, nor is a missing one invented."""
    hf_qwen2(tmp_path, tied=ckpt_tied)
    lacking = "model lacks 1 tensor" if model_tied else "checkpoint lacks 1 tensor"
    with pytest.raises(ValueError, match=f"(?s)tie_word_embeddings={ckpt_tied}.*"
                                         f"tie_word_embeddings={model_tied}.*{lacking}: "
                                         "lm_head.weight"):
        load_qwen2(ours_qwen2(tie_word_embeddings=model_tied), tmp_path)


def test_untied_head_in_a_tied_checkpoint_is_refused(tmp_path) -> None:
    """config.json says tied, yet the file carries an lm_head.weight that is not the embedding."""
    hf_qwen2(tmp_path, tied=True)
    state = load_file(str(tmp_path / "model.safetensors"))
    state["lm_head.weight"] = torch.randn_like(state["model.embed_tokens.weight"])
    save_file(state, str(tmp_path / "model.safetensors"))
    with pytest.raises(ValueError, match="lm_head.weight differs from model.embed_tokens.weight "
                                         "though config.json ties them"):
        load_qwen2(ours_qwen2(), tmp_path)


def test_extra_layers_are_refused_by_tensor_name(tmp_path) -> None:
    hf_qwen2(tmp_path, num_hidden_layers=3)
    with pytest.raises(ValueError, match=r"(?s)num_hidden_layers=3.*num_layers=2.*"
                                         r"lacks 12 tensors.*model\.layers\.2\."):
        load_qwen2(ours_qwen2(), tmp_path)


def test_unexpected_and_missing_tensors_are_named(tmp_path) -> None:
    """Same config, but the file has a tensor the model lacks and lacks one the model has."""
    hf_qwen2(tmp_path)
    state = load_file(str(tmp_path / "model.safetensors"))
    state["model.layers.0.self_attn.k_norm.weight"] = torch.ones(16)
    del state["model.layers.1.mlp.up_proj.weight"]
    save_file(state, str(tmp_path / "model.safetensors"))
    with pytest.raises(ValueError, match=r"(?s)model lacks 1 tensor: "
                                         r"model\.layers\.0\.self_attn\.k_norm\.weight.*"
                                         r"checkpoint lacks 1 tensor: "
                                         r"model\.layers\.1\.mlp\.up_proj\.weight"):
        load_qwen2(ours_qwen2(), tmp_path)


@pytest.mark.parametrize("field,value,ours_field", [
    ("rope_parameters", {"rope_theta": 10000.0, "rope_type": "default"}, "rope_theta"),
    ("rope_theta", 10000.0, "rope_theta"),          # transformers 4 layout of the same field
    ("rms_norm_eps", 1e-5, "rms_norm_eps"),
    ("hidden_act", "gelu", "hidden_act"),
    ("num_key_value_heads", 4, "num_kv_heads"),
    ("vocab_size", 98, "vocab_size"),
    ("use_sliding_window", True, "use_sliding_window"),
    ("rope_scaling", {"rope_type": "yarn", "factor": 4.0}, "rope_scaling"),
    ("model_type", "llama", "model_type"),
])
def test_qwen2_config_mismatch_is_refused_naming_the_field(tmp_path, field, value,
                                                           ours_field) -> None:
    hf_qwen2(tmp_path)
    if field == "rope_theta":           # the transformers 4 layout has no rope_parameters
        cfg = json.loads((tmp_path / "config.json").read_text())
        del cfg["rope_parameters"]
        (tmp_path / "config.json").write_text(json.dumps(cfg))
    edit_config(tmp_path, **{field: value})
    with pytest.raises(ValueError, match=ours_field) as err:
        load_qwen2(ours_qwen2(), tmp_path)
    if ours_field == "rope_theta":      # both values named
        assert "10000.0" in str(err.value) and "1000000.0" in str(err.value)


@pytest.mark.parametrize("field,value", [
    ("layer_norm_eps", 1e-5), ("hidden_act", "gelu"), ("num_channels", 1),
    ("intermediate_size", 96), ("model_type", "clip_vision_model"),
])
def test_siglip_config_mismatch_is_refused_naming_the_field(tmp_path, field, value) -> None:
    hf_siglip(tmp_path)
    edit_config(tmp_path, **{field: value})
    with pytest.raises(ValueError, match=f"{field}={value!r}"):
        load_siglip(ours_siglip(), tmp_path)


def test_missing_config_json_is_refused(tmp_path) -> None:
    hf_qwen2(tmp_path)
    (tmp_path / "config.json").unlink()
    with pytest.raises(ValueError, match="no config.json"):
        load_qwen2(ours_qwen2(), tmp_path)


def test_partial_load_takes_the_tensors_that_fit(tmp_path) -> None:
    """partial=True: a 3-layer checkpoint gives its first two layers to a 2-layer model, with
    one warning naming what was left out; nothing else changes."""
    hf = hf_qwen2(tmp_path, num_hidden_layers=3)
    ours = ours_qwen2()
    with pytest.warns(UserWarning, match=r"(?s)num_hidden_layers=3.*model\.layers\.2\."):
        loaded = load_qwen2(ours, tmp_path, partial=True)
    assert loaded == len(ours.state_dict())
    want = hf.state_dict()
    for name, value in ours.state_dict().items():
        assert torch.equal(value, want["model." + name]), name


def test_shard_index_is_honoured_and_stray_files_ignored(tmp_path) -> None:
    hf = hf_qwen2(tmp_path, max_shard_size="40KB")
    assert (tmp_path / "model.safetensors.index.json").is_file()
    # a stray old file beside the shards that the index does not name: ignored
    stray = {"model.norm.weight": torch.full((64,), 7.0)}
    save_file(stray, str(tmp_path / "zz-old.safetensors"))
    save_file(stray, str(tmp_path / "model.safetensors"))    # also ignored: the index wins
    ours = ours_qwen2()
    assert load_qwen2(ours, tmp_path) == len(ours.state_dict())
    assert torch.equal(ours.norm.weight, hf.model.norm.weight)


def test_without_index_only_model_safetensors_is_read(tmp_path) -> None:
    hf = hf_qwen2(tmp_path)
    save_file({"model.norm.weight": torch.full((64,), 7.0)}, str(tmp_path / "zz-old.safetensors"))
    ours = ours_qwen2()
    load_qwen2(ours, tmp_path)
    assert torch.equal(ours.norm.weight, hf.model.norm.weight)


def test_index_problems_are_named(tmp_path) -> None:
    hf_qwen2(tmp_path, max_shard_size="40KB")
    index_path = tmp_path / "model.safetensors.index.json"
    index = json.loads(index_path.read_text())
    shard = index["weight_map"]["model.norm.weight"]
    # the index names a tensor in another file than the one holding it
    other = index["weight_map"]["model.embed_tokens.weight"]
    assert other != shard
    index["weight_map"]["model.norm.weight"] = other
    index_path.write_text(json.dumps(index))
    with pytest.raises(ValueError, match=f"model.norm.weight.*{shard}.*{other}"):
        load_qwen2(ours_qwen2(), tmp_path)
    # a shard the index names is gone
    index["weight_map"]["model.norm.weight"] = shard
    index_path.write_text(json.dumps(index))
    (tmp_path / shard).unlink()
    with pytest.raises(ValueError, match=f"names {shard}, which is not in the folder"):
        load_qwen2(ours_qwen2(), tmp_path)
    # shards without their index: which files form the checkpoint is unknown
    index_path.unlink()
    with pytest.raises(ValueError, match=r"model-00001-of-\d+\.safetensors.*index"):
        load_qwen2(ours_qwen2(), tmp_path)


def test_siglip_hidden_states_match_transformers(tmp_path) -> None:
    torch.manual_seed(0)
    hf = hf_siglip(tmp_path)
    ours = ours_siglip()
    assert load_siglip(ours, tmp_path) == len(ours.state_dict())
    image = torch.randn(2, 3, 32, 32)
    with torch.no_grad():
        want = hf(pixel_values=image).last_hidden_state
        got = ours(image)
    assert (got - want).abs().max().item() <= 1e-5


def test_siglip_model_folder_loads_the_vision_tower(tmp_path) -> None:
    """A full SiglipModel (text tower, pooling head, logit scale) gives its vision tower."""
    torch.manual_seed(0)
    cfg = transformers.SiglipConfig(
        vision_config={"hidden_size": 48, "intermediate_size": 80, "num_hidden_layers": 2,
                       "num_attention_heads": 4, "image_size": 32, "patch_size": 8},
        text_config={"hidden_size": 32, "intermediate_size": 40, "num_hidden_layers": 1,
                     "num_attention_heads": 2, "vocab_size": 50, "bos_token_id": 1,
                     "eos_token_id": 2})
    hf = transformers.SiglipModel(cfg).eval()
    hf.save_pretrained(tmp_path)
    ours = ours_siglip()
    assert load_siglip(ours, tmp_path) == len(ours.state_dict())
    image = torch.randn(1, 3, 32, 32)
    with torch.no_grad():
        want = hf.vision_model(pixel_values=image).last_hidden_state
    assert (ours(image) - want).abs().max().item() <= 1e-5


def test_siglip_grid_mismatch_is_refused(tmp_path) -> None:
    """A 4 x 4 position grid has the 16 embeddings of a 1 x 16 model, in the wrong layout."""
    hf_siglip(tmp_path)
    ours = ours_siglip(image_height=8, image_width=128)
    with pytest.raises(ValueError, match=r"grid 4 x 4.*1 x 16.*interpolate_pos_encoding"):
        load_siglip(ours, tmp_path)


@pytest.mark.parametrize("height,width", [(24, 48), (48, 48), (8, 128)])
def test_siglip_interpolated_grid_matches_transformers(tmp_path, height, width) -> None:
    """interpolate_pos_encoding=True resamples the grid once at load as transformers does per
    call with interpolate_pos_encoding=True (bicubic, align_corners=False)."""
    torch.manual_seed(0)
    hf = hf_siglip(tmp_path)
    ours = ours_siglip(image_height=height, image_width=width)
    assert load_siglip(ours, tmp_path, interpolate_pos_encoding=True) == len(ours.state_dict())
    image = torch.randn(2, 3, height, width)
    with torch.no_grad():
        want = hf(pixel_values=image, interpolate_pos_encoding=True).last_hidden_state
        got = ours(image)
    assert (got - want).abs().max().item() <= 1e-5


def test_siglip_patch_size_mismatch_is_refused_even_when_interpolating(tmp_path) -> None:
    hf_siglip(tmp_path)
    with pytest.raises(ValueError, match="patch_size=8.*patch_size=16"):
        load_siglip(ours_siglip(patch_size=16), tmp_path, interpolate_pos_encoding=True)


@pytest.mark.parametrize("loader,module", [(load_qwen2, ours_qwen2), (load_siglip, ours_siglip)])
def test_bad_folder_names_the_problem(tmp_path, loader, module) -> None:
    with pytest.raises(ValueError, match="not a directory"):
        loader(module(), tmp_path / "missing")
    with pytest.raises(ValueError, match="no model.safetensors"):
        loader(module(), tmp_path)


def test_bin_only_folder_says_bin_is_not_supported(tmp_path) -> None:
    hf = hf_qwen2(tmp_path)
    (tmp_path / "model.safetensors").unlink()
    torch.save(hf.state_dict(), tmp_path / "pytorch_model.bin")
    with pytest.raises(ValueError, match=r"pytorch_model\.bin.*not supported.*safetensors"):
        load_qwen2(ours_qwen2(), tmp_path)


def test_wrong_preset_shape_is_reported(tmp_path) -> None:
    hf_qwen2(tmp_path)
    with pytest.raises(ValueError, match=r"(?s)intermediate_size=96.*intermediate_size=128.*"
                                         r"has shape \(96, 64\).*expects \(128, 64\)"):
        load_qwen2(ours_qwen2(intermediate_size=128), tmp_path)


def _train_cfg(tmp_path, qwen, siglip):
    from sng.training.config import load_config
    return load_config(None, [
        "data.kind=synthetic", "data.num_workers=0", "data.synthetic_train=16",
        "data.synthetic_val=4", "train.batch_size=16", "train.progress=false",
        "model.decoder.num_layers=1", "model.vision.num_layers=1", "model.vision.image_width=64",
        "train.lr=0", f"train.init_qwen2={qwen}", f"train.init_siglip={siglip}",
        "train.max_steps=1", f"train.out_dir={tmp_path / 'run'}"])


def _train_folders(tmp_path, rope_theta: float = 1e6):
    qwen, siglip = tmp_path / "qwen", tmp_path / "siglip"
    transformers.Qwen2ForCausalLM(transformers.Qwen2Config(
        vocab_size=256, hidden_size=192, intermediate_size=512, num_hidden_layers=1,
        num_attention_heads=6, num_key_value_heads=2, rope_theta=rope_theta,
        tie_word_embeddings=True)).save_pretrained(qwen)
    transformers.SiglipVisionModel(transformers.SiglipVisionConfig(
        hidden_size=128, intermediate_size=384, num_hidden_layers=1, num_attention_heads=4,
        image_size=64, patch_size=16)).save_pretrained(siglip)
    return qwen, siglip


def test_training_starts_from_local_checkpoints(tmp_path) -> None:
    """A preset whose sizes match the folders loads them before the first step."""
    from sng.training.trainer import load_checkpoint, train
    qwen, siglip = _train_folders(tmp_path)
    train(_train_cfg(tmp_path, qwen, siglip))
    state = load_checkpoint(tmp_path / "run" / "last.pt")["model"]
    hf = transformers.Qwen2ForCausalLM.from_pretrained(qwen).state_dict()
    assert torch.equal(state["decoder.layers.0.mlp.up_proj.weight"],
                       hf["model.layers.0.mlp.up_proj.weight"])


def test_training_refuses_a_checkpoint_that_does_not_fit(tmp_path) -> None:
    from sng.training.trainer import train
    qwen, siglip = _train_folders(tmp_path, rope_theta=1e4)
    with pytest.raises(ValueError, match=f"(?s){re.escape(str(qwen))}.*rope_theta=10000.0.*"
                                         "ModelConfig.decoder.rope_theta=1000000.0"):
        train(_train_cfg(tmp_path, qwen, siglip))


# Published config.json values: Qwen/Qwen2.5-0.5B (transformers 4 layout, every field written)
# and the vision part of google/siglip-so400m-patch14-384 (only non-default fields written).
QWEN25_05B = {"architectures": ["Qwen2ForCausalLM"], "attention_dropout": 0.0,
              "bos_token_id": 151643, "eos_token_id": 151643, "hidden_act": "silu",
              "hidden_size": 896, "initializer_range": 0.02, "intermediate_size": 4864,
              "max_position_embeddings": 32768, "max_window_layers": 24, "model_type": "qwen2",
              "num_attention_heads": 14, "num_hidden_layers": 24, "num_key_value_heads": 2,
              "rms_norm_eps": 1e-06, "rope_theta": 1000000.0, "sliding_window": 32768,
              "tie_word_embeddings": True, "torch_dtype": "bfloat16", "use_cache": True,
              "use_sliding_window": False, "vocab_size": 151936}
SIGLIP_SO400M = {"model_type": "siglip", "vision_config": {
    "hidden_size": 1152, "image_size": 384, "intermediate_size": 4304,
    "model_type": "siglip_vision_model", "num_attention_heads": 16, "num_hidden_layers": 27,
    "patch_size": 14}}


def test_published_configs_fit_the_paper_preset() -> None:
    paper = preset("paper")
    assert pretrained._qwen2_config_problems(QWEN25_05B, paper.decoder) == []
    vision = pretrained._siglip_vision_config(SIGLIP_SO400M)
    assert pretrained._siglip_config_problems(vision, paper.vision) == []
    # the tiny preset is refused field by field
    problems = pretrained._qwen2_config_problems(QWEN25_05B, preset("tiny").decoder)
    assert any("hidden_size=896" in p for p in problems)
