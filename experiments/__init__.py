"""Experiment scripts; each writes its tables to ``results/`` with the command that made them."""


def path_flags(args) -> str:
    """The ``--models`` and ``--out`` options a run was given (attributes ``models`` and
    ``out`` of its parsed ``args``, None when left out), as they go on its ``Command:`` line.

    >>> from argparse import Namespace
    >>> path_flags(Namespace(models="models/wide", out=None))
    ' --models models/wide'
    """
    models, out = getattr(args, "models", None), getattr(args, "out", None)
    return (f" --models {models}" if models else "") + (f" --out {out}" if out else "")
