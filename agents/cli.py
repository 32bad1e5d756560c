"""Command-line helpers for the agents' commands: a torch device name as an argparse type,
recipes read and checked, and a dataclass as the CLI (CleanRL's style), so each setting and
its default exist once. The number types (``positive_int``, ``seed_int``,
``positive_float``) are in :mod:`analytic.checks` and the ``--out`` checks in
:mod:`analytic.files`, so that every command uses the same ones.

A frozen dataclass whose fields are made with :func:`cli_field` is its own parser:

>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class Run:
...     steps: int = cli_field(100, type=int, help="env steps")
...     name: str | None = cli_field(None, flag="--out", help="output folder")
...     verbose: bool = cli_field(True, help="print progress")
>>> parser = dataclass_parser(Run)
>>> dataclass_from_args(Run, parser.parse_args([]))
Run(steps=100, name=None, verbose=True)
>>> dataclass_from_args(Run, parser.parse_args(["--steps", "5", "--out", "x", "--no-verbose"]))
Run(steps=5, name='x', verbose=False)
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from pathlib import Path

__all__ = [
    "cli_field",
    "dataclass_from_args",
    "dataclass_parser",
    "device_name",
]


def device_name(text: str) -> str:
    """An ``argparse`` ``type=`` for ``--device``: ``"auto"`` or a torch device this machine
    has (:func:`agents.networks.resolve_device`), kept as text; ``"gpu"`` was torch's
    RuntimeError after the parse.

    >>> device_name("cpu")
    'cpu'
    >>> device_name("gpu")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: device must be 'auto' or a torch device ('cpu', 'cuda', ...
    """
    from .networks import resolve_device

    try:
        resolve_device(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def read_env_block(path, env_id: str = "ThreeFingerCage-v0") -> dict:
    """The ``env_id`` mapping of a zoo-style hyperparameter yaml file (a copy), or a
    ``ValueError`` naming the file and what is wrong: missing, unreadable yaml, not a
    mapping, or no ``env_id`` mapping in it."""
    import yaml

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"no hyperparameter file at {p}")
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ValueError(f"{p} is not readable yaml: {exc}") from None
    doc = {} if doc is None else doc
    if not isinstance(doc, dict) or not isinstance(doc.get(env_id), dict):
        keys = sorted(map(str, doc)) if isinstance(doc, dict) else type(doc).__name__
        raise ValueError(f"{p} has no {env_id!r} mapping (it holds {keys})")
    return dict(doc[env_id])


def check_recipe_numbers(recipe, positive=()) -> None:
    """ValueError unless every ``int`` field of the dataclass ``recipe`` is an integer >= 0
    and every ``float`` field a finite number >= 0 (``True`` is neither); those named in
    ``positive`` must be > 0. For recipes read from yaml, where a typo gives a string.

    >>> from dataclasses import dataclass
    >>> @dataclass
    ... class R:
    ...     steps: int = 10
    ...     lr: float = 1e-3
    >>> check_recipe_numbers(R(steps=-5))
    Traceback (most recent call last):
    ...
    ValueError: steps must be an integer >= 0, got -5
    >>> check_recipe_numbers(R(lr="fast"))
    Traceback (most recent call last):
    ...
    ValueError: lr must be a finite number >= 0, got 'fast'
    """
    from analytic.checks import check_count, is_finite_real

    for f in dataclasses.fields(recipe):
        v, low = getattr(recipe, f.name), 1 if f.name in positive else 0
        if f.type in ("int", int):
            check_count(f.name, v, low)
        elif f.type in ("float", float) and not (is_finite_real(v) and (v > 0 if low else v >= 0)):
            bound = "> 0" if low else ">= 0"
            raise ValueError(f"{f.name} must be a finite number {bound}, got {v!r}")


#: The :func:`cli_field` options kept in a field's ``metadata`` (what argparse is told).
_CLI_KEYS = ("help", "flag", "type", "choices", "nargs", "metavar", "from_cli", "default_help")


def cli_field(
    default=dataclasses.MISSING,
    *,
    help: str,
    default_factory=dataclasses.MISSING,
    flag: str | None = None,
    type=None,
    choices=None,
    nargs=None,
    metavar: str | None = None,
    from_cli=None,
    default_help: str | None = None,
):
    """A dataclass field that is also a command-line option (read by :func:`dataclass_parser`).

    Parameters
    ----------
    default, default_factory
        The field's default, as in :func:`dataclasses.field`; it is the option's default too
        (a string default goes through ``type``, as argparse does).
    help : str
        What the option means (and its units); the default is appended to it.
    flag : str or None
        The option's name; None: ``--`` and the field's name with ``-`` for ``_``. A bool field
        with default True is switched off by ``--no-<name>``; one with default False on by
        ``--<name>``.
    type, choices, nargs, metavar
        As in :meth:`argparse.ArgumentParser.add_argument`; ``type`` None: the annotation's
        type (``int``, ``float``, ``str``; ``X | None`` reads as ``X``).
    from_cli : callable or None
        Applied to the parsed value before it becomes the field (``dict`` for ``key:value``
        pairs parsed into tuples).
    default_help : str or None
        How the help text shows the default; None: ``repr`` of it.
    """
    meta = dict(
        help=help,
        flag=flag,
        type=type,
        choices=choices,
        nargs=nargs,
        metavar=metavar,
        from_cli=from_cli,
        default_help=default_help,
    )
    return dataclasses.field(default=default, default_factory=default_factory, metadata=meta)


def _field_default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise ValueError(f"field {f.name!r} has no default; a CLI field needs one")


def _scalar_type(hint):
    """``int`` of ``int``, ``int | None`` or ``Optional[int]``; None where it is not a scalar."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        hint = args[0] if len(args) == 1 else None
    return hint if hint in (int, float, str) else None


def _cli_fields(cls) -> list[dataclasses.Field]:
    if not dataclasses.is_dataclass(cls):
        raise ValueError(f"expected a dataclass, got {cls!r}")
    return [f for f in dataclasses.fields(cls) if "help" in f.metadata]


def dataclass_parser(cls, *, description: str | None = None) -> argparse.ArgumentParser:
    """An ``argparse`` parser with one option for each :func:`cli_field` of dataclass ``cls``:
    the field's name (or ``flag``), type, choices and default, so none is written twice.

    The parsed namespace has the fields' names; :func:`dataclass_from_args` makes the
    instance. Bad values (a ``type=`` refusing them, a value not in ``choices``) are argparse
    errors: a usage message and exit code 2.
    """
    hints = typing.get_type_hints(cls)
    ap = argparse.ArgumentParser(description=description)
    for f in _cli_fields(cls):
        meta = {k: f.metadata.get(k) for k in _CLI_KEYS}
        default = _field_default(f)
        shown = meta["default_help"] or repr(default)
        help_text = f"{meta['help']} (default: {shown})".replace("%", "%%")
        name = f.name.replace("_", "-")
        if hints.get(f.name) is bool:
            if meta["flag"] is None and default:
                flag, action, does = f"--no-{name}", "store_false", "off"
            else:
                flag, action, does = meta["flag"] or f"--{name}", "store_true", "on"
            text = (
                f"{meta['help']}; this flag turns it {does} (default: {'on' if default else 'off'})"
            )
            ap.add_argument(flag, dest=f.name, action=action, default=default, help=text)
            continue
        kind = meta["type"] or _scalar_type(hints.get(f.name))
        if kind is None:
            raise ValueError(f"field {f.name!r} needs a type= for the command line")
        kw = {k: meta[k] for k in ("choices", "nargs", "metavar") if meta[k] is not None}
        ap.add_argument(
            meta["flag"] or f"--{name}",
            dest=f.name,
            type=kind,
            default=default,
            help=help_text,
            **kw,
        )
    return ap


def dataclass_from_args(cls, namespace: argparse.Namespace):
    """The instance of dataclass ``cls`` from a namespace of :func:`dataclass_parser`."""
    values = {}
    for f in _cli_fields(cls):
        value = getattr(namespace, f.name)
        convert = f.metadata.get("from_cli")
        values[f.name] = convert(value) if convert is not None else value
    return cls(**values)
