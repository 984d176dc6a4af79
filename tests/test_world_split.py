"""A generation split over machines (--shard-index/--num-shards) merges into the same dataset."""

from __future__ import annotations

import json

import pytest

from sng.world.cli import main
from sng.world.dataset import SampleDataset, load_manifest
from sng.world.generate import GenerateConfig, generate, merge

# the benchmark recipe on its grids: 4 short scenes, one per shard
CFG = {"scenes": 4, "seed": 3, "recipe": "benchmark", "kinds": ("grid",),
       "max_duration_s": 10.0, "vehicles": 20, "scenes_per_shard": 1, "workers": 1}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("split")
    whole = generate(root / "whole", GenerateConfig(**CFG), progress=False)
    parts = [root / f"part{i}" for i in range(2)]
    for i, p in enumerate(parts):
        rec = generate(p, GenerateConfig(**CFG, shard_index=i, num_shards=2), progress=False)
        assert rec["tasks"] == [t for t in range(4) if t % 2 == i]
        assert not (p / "manifest.json").exists()  # a part is not a dataset
    return root, whole, parts


def test_split_and_merge_equal_one_run(runs):
    root, whole, parts = runs
    assert whole["samples"] > 0 and len(whole["shards"]) == 4
    merged = merge(root / "merged", parts)
    assert merged == whole
    assert (root / "merged" / "manifest.json").read_bytes() == (
        root / "whole" / "manifest.json").read_bytes()
    for shard in whole["shards"]:
        assert (root / "merged" / shard["path"]).read_bytes() == (
            root / "whole" / shard["path"]).read_bytes()
        assert (root / "merged" / shard["map_path"]).is_file()
    assert len(SampleDataset(root / "merged", "test")) == whole["samples"]


def test_merge_into_a_part_and_through_the_cli(runs, capsys):
    root, whole, parts = runs
    into = root / "into"
    import shutil

    shutil.copytree(parts[0], into)
    assert main(["merge", str(into), str(into), str(parts[1])]) == 0
    assert "samples" in capsys.readouterr().out
    assert load_manifest(into) == whole


def test_merge_refuses_incomplete_or_mixed_parts(runs, tmp_path):
    root, _, parts = runs
    with pytest.raises(ValueError, match=r"parts \[1\] of 2 missing"):
        merge(tmp_path / "a", parts[:1])
    with pytest.raises(ValueError, match="part 0 given twice"):
        merge(tmp_path / "b", [parts[0], parts[0]])
    with pytest.raises(ValueError, match="no part record"):
        merge(tmp_path / "c", [root / "whole"])
    other = tmp_path / "other"
    import shutil

    shutil.copytree(parts[1], other)
    rec = json.loads((other / "part.json").read_text())
    rec["config"]["seed"] = 4
    (other / "part.json").write_text(json.dumps(rec))
    with pytest.raises(ValueError, match=r"config differs in \['seed'\]"):
        merge(tmp_path / "d", [parts[0], other])
    rec["config"]["seed"] = 3
    rec["results"][0]["sha256"] = "0" * 64
    (other / "part.json").write_text(json.dumps(rec))
    with pytest.raises(ValueError, match="sha256"):
        merge(tmp_path / "e", [parts[0], other])
    assert not (tmp_path / "e" / "manifest.json").exists()


def test_bad_split_arguments_name_the_fields():
    with pytest.raises(ValueError, match="shard_index"):
        GenerateConfig(shard_index=2, num_shards=2)
    with pytest.raises(ValueError, match="recipe"):
        GenerateConfig(recipe="everything")
