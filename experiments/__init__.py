"""Experiment scripts; each writes its tables to ``results/`` with the command that made them."""

import contextlib
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def repo_path(path) -> str:
    """``path`` relative to the repository when it lies inside it (for ``Command:`` lines and
    notes), else as given.

    >>> repo_path(ROOT / "models" / "actor" / "seed0.pt")
    'models/actor/seed0.pt'
    """
    p = Path(path)
    try:
        return str(p.resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


def revision(rev: str) -> str:
    """The short hash of the commit ``rev`` names in this repository; ``SystemExit`` naming
    it when it names none (the ``--before`` of the before-and-after tools).

    >>> revision("HEAD") == revision(revision("HEAD"))
    True
    """
    done = subprocess.run(
        ["git", "rev-parse", "--verify", "--short", f"{rev}^{{commit}}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        raise SystemExit(f"--before {rev!r} is not a revision of this repository")
    return done.stdout.strip()


@contextlib.contextmanager
def worktree(short: str):
    """A temporary ``git worktree`` of the commit ``short`` (its path), removed and pruned on
    the way out."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "before"
        subprocess.run(
            ["git", "worktree", "add", "--detach", "-q", str(tree), short], cwd=ROOT, check=True
        )
        try:
            yield tree
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT)
            subprocess.run(["git", "worktree", "prune"], cwd=ROOT)


def results_dir(args) -> Path:
    """The folder a run writes its tables to, made if missing: its ``--out`` when given
    (attribute ``out`` of the parsed ``args``), else ``runs/smoke`` for a ``--smoke`` run,
    else ``results/``.

    >>> from argparse import Namespace
    >>> import shutil, tempfile
    >>> d = tempfile.mkdtemp()
    >>> results_dir(Namespace(out=d, smoke=True)) == Path(d)
    True
    >>> shutil.rmtree(d)
    """
    out = getattr(args, "out", None)
    smoke = getattr(args, "smoke", False)
    path = Path(out) if out else (ROOT / "runs" / "smoke" if smoke else ROOT / "results")
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_lines(args, name: str, lines) -> Path:
    """``lines`` (markdown), one per line, as ``name`` in :func:`results_dir`; its path."""
    path = results_dir(args) / name
    from analytic.files import atomic_write_text

    return atomic_write_text(path, "\n".join(lines) + "\n")


def path_flags(args) -> str:
    """The ``--models`` and ``--out`` options a run was given (attributes ``models`` and
    ``out`` of its parsed ``args``, None when left out), as they go on its ``Command:`` line.

    >>> from argparse import Namespace
    >>> path_flags(Namespace(models="models/wide", out=None))
    ' --models models/wide'
    """
    models, out = getattr(args, "models", None), getattr(args, "out", None)
    return (f" --models {models}" if models else "") + (f" --out {out}" if out else "")


def validation_sets(ap, text: str) -> list[str]:
    """The validation sets named in the comma-separated ``text`` (``--sets``), or
    ``ap.error`` (argparse's exit with a message) unless they are distinct names of
    :data:`agents.scorer.train.Validation.ALL_SETS`.

    >>> import argparse
    >>> validation_sets(argparse.ArgumentParser(), "train,beyond_near")
    ['train', 'beyond_near']
    """
    from agents.scorer.train import Validation

    chosen = [st for st in text.split(",") if st]
    if not chosen or len(set(chosen)) != len(chosen) or set(chosen) - set(Validation.ALL_SETS):
        ap.error(
            f"--sets must be distinct names from {', '.join(Validation.ALL_SETS)}, got {text!r}"
        )
    return chosen


def check_table_name(ap, name: str) -> str:
    """``name`` (``--table``) when it is a plain file name ending in ``.md``, else
    ``ap.error``.

    >>> import argparse
    >>> check_table_name(argparse.ArgumentParser(), "tune_actor.md")
    'tune_actor.md'
    """
    if Path(name).name != name or not name.endswith(".md"):
        ap.error(f"--table must be a plain file name ending in .md, got {name!r}")
    return name
