"""What the agents write and read back: checkpoints, label sets and placement datasets.

A crafted checkpoint must be refused without running its code; a failed save must leave the
previous file as it was; a path without ``.npz`` names the same file for saver and loader;
label files with bad arrays and files that are not datasets are refused with a ``ValueError``
naming the file and the problem.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from agents.checkpoints import load_checkpoint, save_checkpoint, weights_digest
from agents.paths import npz_path, plain_data
from agents.scorer.actor import save_actor_run
from agents.scorer.labels import LabelSet
from agents.scorer.model import ScorerNet, load_scorer
from agents.supervised.dataset import PlacementDataset
from agents.supervised.model import PlacementNet
from agents.supervised.policy import load_placement_net, save_placement_net
from analytic.files import atomic_write, atomic_write_text

torch.set_num_threads(1)


# ----------------------------------------------------------------------------- tiny objects
def _labels(n: int = 3, m: int = 4) -> LabelSet:
    """A valid label set of ``n`` 16 x 16 images with ``m`` candidates each."""
    rng = np.random.default_rng(0)
    polygons = np.full((n, 8, 2), np.nan)
    polygons[:, :3] = [[0.0, 0.0], [0.05, 0.0], [0.0, 0.05]]
    oracle = np.full((n, 6), np.nan, np.float32)
    oracle[0] = 0.25
    return LabelSet(
        images=rng.integers(0, 256, (n, 16, 16), dtype=np.uint8),
        candidates=rng.uniform(-1.0, 1.0, (n, m, 6)).astype(np.float32),
        robust=(rng.integers(0, 33, (n, m)) / 32).astype(np.float32),
        complete=rng.random((n, m)) < 0.5,
        source=rng.integers(0, 4, (n, m)).astype(np.uint8),
        oracle=oracle,
        polygons=polygons,
        poses=np.zeros((n, 3)),
        cameras=np.array(["{}"] * n),
        families=np.array(["polygon"] * n),
        meta={"object_set": "train", "seed": 0},
    )


def _dataset(meta: dict | None = None, n: int = 2) -> PlacementDataset:
    return PlacementDataset(
        np.zeros((n, 16, 16), np.uint8),
        np.zeros((n, 6), np.float32),
        np.zeros(n, np.float32),
        np.arange(n, dtype=np.int32),
        {"seed": 0} if meta is None else meta,
    )


def _net() -> PlacementNet:
    torch.manual_seed(0)
    return PlacementNet(width=8, features_dim=16)


# ----------------------------------------------------------------------------- checkpoints
class _Payload:
    """Unpickles as a call that writes ``marker``: what a crafted checkpoint would do."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"open({str(self.marker)!r}, 'w').write('code ran')",))


@pytest.mark.parametrize("loader", [load_scorer, load_placement_net])
def test_a_crafted_checkpoint_is_refused_without_running_its_code(tmp_path, loader):
    marker = tmp_path / "pwned.txt"
    evil = tmp_path / "evil.pt"
    blob = {"config": {}, "state_dict": {}, "extra": {"x": _Payload(marker)}}
    torch.save(blob, evil)
    with pytest.raises(ValueError, match=re.escape(str(evil))) as err:
        loader(evil)
    assert "only tensors and plain Python values are loaded" in str(err.value)
    assert "weights_only` set to `False`" not in str(err.value)  # no advice to load it unsafely
    assert not marker.exists()
    torch.load(evil, weights_only=False)  # the payload is live: trusting the file runs it
    assert marker.read_text() == "code ran"


def test_checkpoint_metadata_is_stored_as_plain_python(tmp_path):
    extra = {
        "seed": np.int64(3),
        "loss": np.float64(0.25),
        "ok": np.bool_(True),
        "data": Path("data/x.npz"),
        "curve": np.array([1.0, 2.0]),
        "hw": (np.int32(64), 64),
    }
    path = save_placement_net(_net(), tmp_path / "net.pt", extra)
    torch.load(path, weights_only=True)  # readable by the safe loader as it stands
    back = load_placement_net(path).extra
    assert back == {"seed": 3, "loss": 0.25, "ok": True, "data": "data/x.npz",
                    "curve": [1.0, 2.0], "hw": (64, 64)}  # fmt: skip
    assert [type(back[k]) for k in ("seed", "loss", "ok", "data")] == [int, float, bool, str]


def test_unsavable_metadata_is_refused_before_the_file_is_touched(tmp_path):
    path = save_placement_net(_net(), tmp_path / "net.pt", {"note": "old"})
    before = path.read_bytes()
    with pytest.raises(ValueError, match=r"extra\['note'\] is a function"):
        save_placement_net(_net(), path, {"note": lambda: 0})
    assert path.read_bytes() == before and os.listdir(tmp_path) == ["net.pt"]


def test_every_committed_checkpoint_loads_safely():
    root = Path(__file__).resolve().parents[1] / "models"
    files = sorted(root.rglob("*.pt"))
    if not files:
        pytest.skip("no committed checkpoints in this checkout")
    for f in files:
        config = torch.load(f, map_location="cpu", weights_only=True)["config"]
        net = (load_scorer if "crop_hw" in config else load_placement_net)(f)
        assert isinstance(net, (ScorerNet, PlacementNet)), f


# ----------------------------------------------------------------------------- atomic saves
def _broken_writer(error: BaseException):
    """A stand-in for ``torch.save`` / ``np.savez_compressed`` that fails half way."""

    def write(*args, **kwargs):  # torch.save(obj, file), np.savez_compressed(file, **arrays)
        file = next(a for a in args if hasattr(a, "write"))
        file.write(b"PK\x03\x04 the first bytes of an archive")
        raise error

    return write


def _save_checkpoint(path):
    return save_checkpoint(_net(), path, {"n": 1})


def _save_labels(path):
    return _labels().save(path)


def _save_dataset(path):
    return _dataset().save(path)


_SAVERS = {
    "checkpoint": (_save_checkpoint, "net.pt", (torch, "save")),
    "labels": (_save_labels, "labels.npz", (np, "savez_compressed")),
    "dataset": (_save_dataset, "data.npz", (np, "savez_compressed")),
}


@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt()], ids=repr)
@pytest.mark.parametrize("kind", sorted(_SAVERS))
def test_a_failed_save_leaves_the_previous_file_as_it_was(tmp_path, monkeypatch, kind, error):
    save, name, (module, attr) = _SAVERS[kind]
    path = save(tmp_path / name)
    before = path.read_bytes()
    monkeypatch.setattr(module, attr, _broken_writer(error))
    with pytest.raises(type(error)):
        save(path)
    with pytest.raises(type(error)):
        save(tmp_path / "sub" / name)  # a new file: nothing is left behind either
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.rglob("*")) == sorted([name, "sub"])
    monkeypatch.undo()
    assert save(path) == path and path.is_file()  # and a good save still replaces it


def test_atomic_write_gives_an_ordinary_file(tmp_path):
    target = tmp_path / "new" / "file.bin"
    with atomic_write(target) as fh:
        fh.write(b"data")
    mask = os.umask(0)
    os.umask(mask)
    assert target.read_bytes() == b"data"
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
    assert os.listdir(target.parent) == ["file.bin"]


def test_atomic_write_writes_through_a_symbolic_link(tmp_path):
    """A linked model file (``models/x.pt -> /data/x.pt``) keeps its link, as with ``open``:
    ``os.replace`` on the link itself would have put a file in its place."""
    store = tmp_path / "store" / "actor.pt"
    store.parent.mkdir()
    store.write_bytes(b"old")
    link = tmp_path / "models" / "actor.pt"
    link.parent.mkdir()
    link.symlink_to(store)
    with atomic_write(link) as fh:
        fh.write(b"new")
    assert link.is_symlink() and os.readlink(link) == str(store)
    assert store.read_bytes() == b"new" and os.listdir(store.parent) == ["actor.pt"]


def test_atomic_write_refuses_a_link_loop_and_follows_a_relative_link(tmp_path):
    loop = tmp_path / "loop.pt"
    loop.symlink_to(loop.name)
    with pytest.raises(OSError, match="symbolic links"), atomic_write(loop) as fh:
        fh.write(b"never")
    assert loop.is_symlink() and sorted(os.listdir(tmp_path)) == ["loop.pt"]
    (tmp_path / "data").mkdir()
    rel = tmp_path / "rel.pt"
    rel.symlink_to(os.path.join("data", "x.pt"))  # relative, dangling
    with atomic_write(rel) as fh:
        fh.write(b"x")
    assert rel.is_symlink() and (tmp_path / "data" / "x.pt").read_bytes() == b"x"


def _disk_full_after(monkeypatch, n_ok: int) -> None:
    """Make every ``os.fsync`` after the first ``n_ok`` fail as a full disk would."""
    calls = []

    def fsync(fd):
        calls.append(fd)
        if len(calls) > n_ok:
            raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", fsync)


def test_a_failed_log_or_config_write_leaves_the_previous_one(tmp_path, monkeypatch):
    out = tmp_path / "run"
    save_actor_run(out, _net(), {"n": 1}, {"seed": 0})
    atomic_write_text(out / "config.yml", "seed: 0\n")
    log, config = (out / "log.json").read_bytes(), (out / "config.yml").read_bytes()
    _disk_full_after(monkeypatch, 1)  # actor.pt is written, its log.json is not
    with pytest.raises(OSError, match="disk full"):
        save_actor_run(out, _net(), {"n": 2}, {"seed": 1, "curve": list(range(1000))})
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(out / "config.yml", "seed: 1\n" * 1000)
    assert (out / "log.json").read_bytes() == log and (out / "config.yml").read_bytes() == config
    assert sorted(os.listdir(out)) == ["actor.pt", "config.yml", "log.json"]  # no temporary
    monkeypatch.undo()
    save_actor_run(out, _net(), {"n": 2}, {"seed": 1})
    assert json.loads((out / "log.json").read_text()) == {"seed": 1}


def test_plain_data_names_what_cannot_be_saved():
    assert plain_data({"a": [np.float32(0.5), {"b": None}]}) == {"a": [0.5, {"b": None}]}
    with pytest.raises(ValueError, match=r"meta\['a'\]\[1\] is a set"):
        plain_data({"a": [1, {2}]}, "meta")


# ----------------------------------------------------------------------------- label sets
def test_a_label_path_without_suffix_names_the_file_written(tmp_path):
    labels = _labels()
    path = labels.save(tmp_path / "mylabels")
    assert path == tmp_path / "mylabels.npz" == npz_path(tmp_path / "mylabels")
    assert path.is_file() and os.listdir(tmp_path) == ["mylabels.npz"]
    for name in ("mylabels", "mylabels.npz"):
        assert LabelSet.load(tmp_path / name).digest() == labels.digest()
    assert labels.save(tmp_path / "v1.2") == tmp_path / "v1.2.npz"
    renamed = tmp_path / "renamed.bin"  # an existing file of another name is read as it is
    renamed.write_bytes(path.read_bytes())
    assert LabelSet.load(renamed).digest() == labels.digest()


def test_a_recipe_finds_its_label_cache_without_the_suffix(tmp_path, monkeypatch):
    import agents.scorer.train as train

    def no_labelling(**kwargs):
        raise AssertionError("the cache was missed: labels are being made again")

    monkeypatch.setattr(train, "make_labels", no_labelling)
    replace(_labels(), meta={"object_set": "wide"}).save(tmp_path / "mylabels")
    recipe = train.ScorerRecipe(labels=str(tmp_path / "mylabels"), steps=1)
    # The cache is read (then refused for its object set, before any training).
    with pytest.raises(ValueError, match=r"mylabels\.npz holds labels of the 'wide' set"):
        train.train_scorer(recipe, progress=False)


def _set(x, at, value=np.nan):
    """A copy of ``x`` with ``value`` at index ``at``."""
    x = x.copy()
    x[at] = value
    return x


_BAD_LABELS = {
    "robust nan": (dict(robust=lambda a: _set(a, (1, 2))), "'robust'.*not finite"),
    "robust above 1": (dict(robust=lambda a: a + 1.5), "'robust'.*in \\[0, 1\\]"),
    "robust cut": (dict(robust=lambda a: a[:, :2]), "'robust' has shape \\(3, 2\\)"),
    "candidates inf": (
        dict(candidates=lambda a: _set(a, (2, 1, 0), np.inf)),
        "'candidates'.*\\[-1, 1\\]",
    ),
    "one image short": (dict(poses=lambda a: a[:2]), "'poses' has shape \\(2, 3\\)"),
    "images float": (dict(images=lambda a: a.astype(np.float32)), "'images' has dtype float32"),
    "complete int": (dict(complete=lambda a: a.astype(np.int8)), "'complete' has dtype int8"),
    "unknown source": (dict(source=lambda a: a + 7), "'source'.*SOURCE_"),
    "oracle half nan": (dict(oracle=lambda a: _set(a, (0, 3))), "'oracle'.*whole row"),
    "polygon inf": (dict(polygons=lambda a: _set(a, (0, 1, 1), -np.inf)), "'polygons'.*finite"),
    "polygon of 2": (dict(polygons=lambda a: _set(a, (1, 2))), "'polygons'.*2 vertices"),
    "pose nan": (dict(poses=lambda a: _set(a, (2, 0))), "'poses'.*finite"),
}


@pytest.mark.parametrize("case", sorted(_BAD_LABELS))
def test_a_label_file_with_bad_arrays_is_refused(tmp_path, case):
    changes, why = _BAD_LABELS[case]
    good = _labels()
    bad = replace(good, **{k: f(getattr(good, k)) for k, f in changes.items()})
    path = bad.save(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match=re.escape(str(path))) as err:
        LabelSet.load(path)
    assert "not a valid scorer label set" in str(err.value)
    assert re.search(why, str(err.value)), str(err.value)


def test_a_label_file_with_a_bad_meta_or_a_missing_array_is_refused(tmp_path):
    arrays = {k: getattr(_labels(), k) for k in LabelSet._ARRAYS}
    listed = tmp_path / "listed.npz"
    np.savez_compressed(listed, **arrays, meta=np.array(json.dumps([1, 2])))
    with pytest.raises(ValueError, match="its meta is a JSON list"):
        LabelSet.load(listed)
    short = tmp_path / "short.npz"
    np.savez_compressed(short, **{k: v for k, v in arrays.items() if k != "families"}, meta="{}")
    with pytest.raises(ValueError, match="not a scorer label set.*families"):
        LabelSet.load(short)
    assert len(LabelSet.load(_labels().save(tmp_path / "good.npz"))) == 3  # a good one loads


# ----------------------------------------------------------------------------- datasets
def _bad_dataset_files(tmp_path) -> dict[str, Path]:
    empty = tmp_path / "empty.npz"
    empty.touch()
    empty_pt = tmp_path / "empty.pt"  # another name: the file itself is read, not empty.pt.npz
    empty_pt.touch()
    text = tmp_path / "text.npz"
    text.write_text("images, actions\n1, 2\n")
    folder = tmp_path / "folder.npz"
    folder.mkdir()
    npy = tmp_path / "array.npz"
    with open(npy, "wb") as fh:
        np.save(fh, np.zeros(3))
    labels = _labels().save(tmp_path / "labels.npz")
    return {
        "missing": (tmp_path / "missing.npz", "no placement dataset at"),
        "directory": (folder, "no placement dataset at"),
        "empty": (empty, "is not a placement dataset \\(EOFError"),
        "empty .pt": (empty_pt, "empty.pt is not a placement dataset \\(EOFError"),
        "text": (text, "is not a placement dataset"),
        "npy": (npy, "is not a placement dataset"),
        "label set": (labels, "without actions, margins, shape_ids"),
    }


def test_a_bad_dataset_file_is_a_value_error_naming_it(tmp_path):
    for kind, (path, why) in _bad_dataset_files(tmp_path).items():
        with pytest.raises(ValueError, match=re.escape(str(path))) as err:
            PlacementDataset.load(path)
        msg = str(err.value)
        assert re.search(why, msg), (kind, msg)
        assert "python -m agents.supervised.dataset" in msg, kind
        if "no placement dataset" not in msg:
            assert "expected a .npz file written by PlacementDataset.save" in msg, kind


def test_dataset_meta_with_numpy_scalars_round_trips(tmp_path):
    meta = {
        "seed": np.int64(0),
        "clearance_m": np.float64(0.001),
        "env_kwargs": {"object_set": "train", "object_pool_size": None},
        "hw": (np.int32(64), 64),
    }
    path = _dataset(meta).save(tmp_path / "ds")
    assert path == tmp_path / "ds.npz" and path.is_file()
    back = PlacementDataset.load(tmp_path / "ds")
    assert back.meta == {
        "seed": 0,
        "clearance_m": 0.001,
        "env_kwargs": {"object_set": "train", "object_pool_size": None},
        "hw": [64, 64],  # JSON has lists, not tuples
    }
    assert type(back.meta["seed"]) is int and len(back) == 2


def test_a_dataset_written_with_a_repr_meta_still_loads(tmp_path):
    ds = _dataset()
    old = tmp_path / "old.npz"
    arrays = {k: getattr(ds, k) for k in PlacementDataset._ARRAYS}
    np.savez_compressed(old, **arrays, meta=np.array(repr({"seed": 0, "hw": (64, 64)})))
    assert PlacementDataset.load(old).meta == {"seed": 0, "hw": (64, 64)}
    np.savez_compressed(old, **arrays, meta=np.array("[1, 2]"))
    with pytest.raises(ValueError, match="meta is a list, not a dict"):
        PlacementDataset.load(old)
    np.savez_compressed(old, **arrays, meta=np.array("__import__('os')"))
    with pytest.raises(ValueError, match="is not a placement dataset"):
        PlacementDataset.load(old)


def test_load_checkpoint_still_names_a_missing_file():
    with pytest.raises(ValueError, match="no linear net at no/such.pt; train one"):
        load_checkpoint("no/such.pt", PlacementNet, what="linear net", writer="w", hint="train one")


def _tiny_scorer() -> ScorerNet:
    torch.manual_seed(0)
    return ScorerNet(width=4, embed=8)


def test_a_checkpoint_with_nan_weights_is_refused(tmp_path):
    """A NaN weight loaded silently and the agent acted with NaN fingers."""
    net = _tiny_scorer()
    with torch.no_grad():
        net.rho[0].weight[0, 0] = float("nan")
    p = save_checkpoint(net, tmp_path / "nan.pt")
    with pytest.raises(ValueError, match=r"nan.pt is not a usable cage scorer: its weights "):
        load_scorer(p)


def test_bytes_changed_inside_a_checkpoint_are_refused_by_its_digest(tmp_path):
    """``torch.load`` does not check the archive's CRCs: 400 changed bytes in a weight tensor
    loaded as other weights. The digest stored at save time refuses them; a file saved before
    the digest was stored (none in it) still loads."""
    import zipfile

    net = _tiny_scorer()
    good = save_checkpoint(net, tmp_path / "good.pt")
    assert torch.load(good, weights_only=True)["digest"] == weights_digest(net)
    with zipfile.ZipFile(good) as z:
        entries = {i.filename: z.read(i) for i in z.infolist()}
    data = max((n for n in entries if "/data/" in n), key=lambda n: len(entries[n]))
    flipped = bytearray(entries[data])
    flipped[8:16] = bytes(b ^ 0x10 for b in flipped[8:16])  # a few weights, still finite
    bad = tmp_path / "bad.pt"
    with zipfile.ZipFile(bad, "w", zipfile.ZIP_STORED) as z:
        for name, blob in entries.items():
            z.writestr(name, bytes(flipped) if name == data else blob)
    loaded = torch.load(bad, weights_only=True)  # torch reads it without complaint
    assert all(torch.isfinite(t).all() for t in loaded["state_dict"].values())
    with pytest.raises(ValueError, match=r"bad.pt is corrupt: its weights do not match"):
        load_scorer(bad)
    old = tmp_path / "old.pt"
    torch.save({k: v for k, v in torch.load(good, weights_only=True).items() if k != "digest"}, old)
    assert weights_digest(load_scorer(old)) == weights_digest(net)


@pytest.mark.parametrize(
    ("change", "why"),
    [
        (dict(actions=np.full((2, 7), 0.1, np.float32)), r"array actions has shape \(2, 7\)"),
        (dict(margins=np.ones(3, np.float32)), r"array margins has shape \(3,\), expected"),
        (dict(actions=np.full((2, 6), 5.0, np.float32)), r"12 values outside \[-1, 1\]"),
        (dict(margins=np.array([0.01, np.nan], np.float32)), r"margins holds 1 values"),
        (dict(images=np.zeros((2, 8, 8), np.float32)), r"images has dtype float32"),
        (dict(shape_ids=np.zeros(2, np.float64)), r"shape_ids has dtype float64"),
    ],
)
def test_a_dataset_file_with_bad_arrays_is_refused(tmp_path, change, why):
    """A dataset of 7 actions for 10 images loaded and failed inside torch at training; one
    with actions of 5.0 and NaN margins trained and saved a model."""
    ds = _dataset()
    arrays = {**{k: getattr(ds, k) for k in PlacementDataset._ARRAYS}, **change}
    path = tmp_path / "bad.npz"
    np.savez_compressed(path, **arrays, meta=np.array("{}"))
    with pytest.raises(ValueError, match=why):
        PlacementDataset.load(path)
