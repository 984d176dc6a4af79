"""Our Qwen2 decoder and SigLIP tower reproduce Hugging Face's on the same random weights."""

from __future__ import annotations

import pytest
import torch

transformers = pytest.importorskip("transformers")  # test-only dependency

from sng.models.config import DecoderConfig, VisionConfig  # noqa: E402
from sng.models.layers import Qwen2Decoder, SiglipVision  # noqa: E402
from sng.models.pretrained import load_qwen2, load_siglip  # noqa: E402


def test_qwen2_hidden_states_match_transformers(tmp_path) -> None:
    torch.manual_seed(0)
    hf_cfg = transformers.Qwen2Config(vocab_size=97, hidden_size=64, intermediate_size=96,
                                      num_hidden_layers=2, num_attention_heads=4,
                                      num_key_value_heads=2, rope_theta=1e6, rms_norm_eps=1e-6,
                                      tie_word_embeddings=True, max_position_embeddings=128,
                                      attn_implementation="eager")
    hf = transformers.Qwen2ForCausalLM(hf_cfg).eval()
    hf.save_pretrained(tmp_path)
    ours = Qwen2Decoder(DecoderConfig(vocab_size=97, hidden_size=64, intermediate_size=96,
                                      num_layers=2, num_heads=4, num_kv_heads=2)).eval()
    assert load_qwen2(ours, tmp_path) == len(ours.state_dict())
    ids = torch.randint(0, 97, (2, 11))
    with torch.no_grad():
        want = hf.model(input_ids=ids).last_hidden_state
        got = ours(ours.embed_tokens(ids))
        logits_want = hf(input_ids=ids).logits
    assert (got - want).abs().max().item() <= 1e-5
    assert (ours.lm_logits(got) - logits_want).abs().max().item() <= 1e-4


def test_siglip_hidden_states_match_transformers(tmp_path) -> None:
    torch.manual_seed(0)
    hf_cfg = transformers.SiglipVisionConfig(hidden_size=48, intermediate_size=80,
                                             num_hidden_layers=2, num_attention_heads=4,
                                             image_size=32, patch_size=8,
                                             attn_implementation="eager")
    hf = transformers.SiglipVisionModel(hf_cfg).eval()
    hf.save_pretrained(tmp_path)
    ours = SiglipVision(VisionConfig(image_width=32, image_height=32, patch_size=8,
                                     hidden_size=48, intermediate_size=80, num_layers=2,
                                     num_heads=4)).eval()
    assert load_siglip(ours, tmp_path) == len(ours.state_dict())
    image = torch.randn(2, 3, 32, 32)
    with torch.no_grad():
        want = hf(pixel_values=image).last_hidden_state
        got = ours(image)
    assert (got - want).abs().max().item() <= 1e-5


@pytest.mark.parametrize("loader,module", [
    (load_qwen2, lambda: Qwen2Decoder(DecoderConfig(vocab_size=97, hidden_size=64,
                                                    intermediate_size=96, num_layers=2,
                                                    num_heads=4, num_kv_heads=2))),
    (load_siglip, lambda: SiglipVision(VisionConfig(image_width=32, image_height=32,
                                                    patch_size=8, hidden_size=48,
                                                    intermediate_size=80, num_layers=2,
                                                    num_heads=4))),
])
def test_bad_folder_names_the_problem(tmp_path, loader, module) -> None:
    with pytest.raises(ValueError, match="not a directory"):
        loader(module(), tmp_path / "missing")
    with pytest.raises(ValueError, match="no \\*.safetensors"):
        loader(module(), tmp_path)


def test_wrong_preset_shape_is_reported(tmp_path) -> None:
    hf_cfg = transformers.Qwen2Config(vocab_size=97, hidden_size=64, intermediate_size=96,
                                      num_hidden_layers=2, num_attention_heads=4,
                                      num_key_value_heads=2, tie_word_embeddings=True)
    transformers.Qwen2ForCausalLM(hf_cfg).save_pretrained(tmp_path)
    ours = Qwen2Decoder(DecoderConfig(vocab_size=97, hidden_size=64, intermediate_size=128,
                                      num_layers=2, num_heads=4, num_kv_heads=2))
    with pytest.raises(ValueError, match="has shape"):
        load_qwen2(ours, tmp_path)


def test_training_starts_from_local_checkpoints(tmp_path) -> None:
    """A preset whose sizes match the folders loads them before the first step."""
    from sng.training.config import load_config
    from sng.training.trainer import load_checkpoint, train
    qwen, siglip = tmp_path / "qwen", tmp_path / "siglip"
    transformers.Qwen2ForCausalLM(transformers.Qwen2Config(
        vocab_size=256, hidden_size=192, intermediate_size=512, num_hidden_layers=1,
        num_attention_heads=6, num_key_value_heads=2, tie_word_embeddings=True)).save_pretrained(
            qwen)
    transformers.SiglipVisionModel(transformers.SiglipVisionConfig(
        hidden_size=128, intermediate_size=384, num_hidden_layers=1, num_attention_heads=4,
        image_size=64, patch_size=16)).save_pretrained(siglip)
    cfg = load_config(None, [
        "data.kind=synthetic", "data.num_workers=0", "data.synthetic_train=16",
        "data.synthetic_val=4", "train.batch_size=16", "train.progress=false",
        "model.decoder.num_layers=1", "model.vision.num_layers=1", "model.vision.image_width=64",
        "train.lr=0", f"train.init_qwen2={qwen}", f"train.init_siglip={siglip}",
        "train.max_steps=1", f"train.out_dir={tmp_path / 'run'}"])
    train(cfg)
    state = load_checkpoint(tmp_path / "run" / "last.pt")["model"]
    hf = transformers.Qwen2ForCausalLM.from_pretrained(qwen).state_dict()
    assert torch.equal(state["decoder.layers.0.mlp.up_proj.weight"],
                       hf["model.layers.0.mlp.up_proj.weight"])
