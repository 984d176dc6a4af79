"""Sharded on-disk samples: one file per shard, random access by index, atomic completion.

Layout of ``shard-NNNNN.sng``::

    b"SNGSHARD1\\n"
    record*        each: uint64 little-endian length + pickle (protocol 5) of a dict
    index          pickle of {"scenes": {scene_id: offset}, "samples": [offset, ...]}
    uint64 index offset, b"SNGEND1\\n"

Scene records hold what every sample of a scene shares (route centerline, maneuvers), so the
route is stored once per scene; sample records hold the rest of ``sng.sample.Sample`` (a field a
record lacks takes the Sample's default). Which fields a dataset's samples hold is its
FORMAT_VERSION, written in its manifest (``format_version``).
A shard is written to ``<name>.partial`` and renamed when complete: a file with the final name
is always whole. Shards are pickle files: read only shards you (or this tool) wrote.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
import struct
from pathlib import Path

from sng.sample import Sample

# The dataset format (manifest ``format_version``). 2: samples carry the content-hash id of
# their map in maps/ and their ego lane's speed limit (Sample.map_id, Sample.speed_limit_mps);
# 1: they do not (sng.eval.data reads those the old way, from the manifest and the map).
FORMAT_VERSION = 2
MAGIC = b"SNGSHARD1\n"
END = b"SNGEND1\n"
_SCENE_FIELDS = ("route_xy", "maneuvers")


class ShardWriter:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise ValueError(f"{self.path.parent}: output folder does not exist")
        if not os.access(self.path.parent, os.W_OK):
            raise ValueError(f"{self.path.parent}: output folder is not writable")
        self.partial = self.path.with_name(self.path.name + ".partial")
        self._f = open(self.partial, "wb")
        self._f.write(MAGIC)
        self._scenes: dict[str, int] = {}
        self._samples: list[int] = []

    def _record(self, obj: dict) -> int:
        off = self._f.tell()
        data = pickle.dumps(obj, protocol=5)
        self._f.write(struct.pack("<Q", len(data)))
        self._f.write(data)
        return off

    def add(self, sample: Sample) -> None:
        if sample.scene_id not in self._scenes:
            self._scenes[sample.scene_id] = self._record(
                {"scene_id": sample.scene_id, **{k: getattr(sample, k) for k in _SCENE_FIELDS}})
        d = {f.name: getattr(sample, f.name) for f in dataclasses.fields(Sample)
             if f.name not in _SCENE_FIELDS}
        self._samples.append(self._record(d))

    def __len__(self) -> int:
        return len(self._samples)

    def close(self) -> Path:
        off = self._record({"scenes": self._scenes, "samples": self._samples})
        self._f.write(struct.pack("<Q", off))
        self._f.write(END)
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()
        os.replace(self.partial, self.path)
        return self.path

    def abort(self) -> None:
        if not self._f.closed:
            self._f.close()
        self.partial.unlink(missing_ok=True)

    def __enter__(self) -> ShardWriter:
        return self

    def __exit__(self, exc_type, *_) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


class ShardReader:
    """Random access to one shard. Opens its file lazily, again after a fork (worker processes)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if not self.path.is_file():
            raise ValueError(f"{self.path}: shard does not exist")
        with open(self.path, "rb") as f:
            if f.read(len(MAGIC)) != MAGIC:
                raise ValueError(f"{self.path}: not a shard (bad magic)")
            f.seek(0, os.SEEK_END)
            size = f.tell()
            if size < len(MAGIC) + 8 + len(END):
                raise ValueError(f"{self.path}: shard truncated ({size} bytes)")
            f.seek(size - len(END) - 8)
            (off,) = struct.unpack("<Q", f.read(8))
            if f.read(len(END)) != END or off >= size:
                raise ValueError(f"{self.path}: shard incomplete (no index at the end)")
            index = self._read_at(f, off)
        self._scene_off: dict[str, int] = index["scenes"]
        self._offsets: list[int] = index["samples"]
        self._scenes: dict[str, dict] = {}
        self._f = None
        self._pid = -1

    @staticmethod
    def _read_at(f, off: int) -> dict:
        f.seek(off)
        (n,) = struct.unpack("<Q", f.read(8))
        return pickle.loads(f.read(n))

    def _file(self):
        if self._f is None or self._pid != os.getpid():
            self._f = open(self.path, "rb")
            self._pid = os.getpid()
        return self._f

    def __len__(self) -> int:
        return len(self._offsets)

    def __getitem__(self, i: int) -> Sample:
        if not -len(self) <= i < len(self):
            raise IndexError(f"{self.path}: sample {i} out of range [0, {len(self)})")
        f = self._file()
        d = self._read_at(f, self._offsets[i])
        sid = d["scene_id"]
        if sid not in self._scenes:
            self._scenes[sid] = self._read_at(f, self._scene_off[sid])
        scene = self._scenes[sid]
        return Sample(**d, **{k: scene[k] for k in _SCENE_FIELDS})

    def __getstate__(self) -> dict:
        st = self.__dict__.copy()
        st["_f"], st["_pid"] = None, -1
        return st
