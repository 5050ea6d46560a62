"""Settings as dataclasses whose fields carry help text and ranges: one schema, turned into CLI
flags (and validated) here, so the command line and the code cannot drift apart."""

from __future__ import annotations

import argparse
import dataclasses
import math
from dataclasses import field
from typing import Any

from .errors import UserError


def setting(default: Any, help: str, lo: float | None = None, hi: float | None = None,
            choices: tuple | None = None):
    return field(default=default, metadata={"help": help, "lo": lo, "hi": hi, "choices": choices})


def finite_float(text: str) -> float:
    """argparse type of every float flag: NaN passes any range check (every comparison is
    false) and inf is no setting either (`--time-limit nan` ran the reference forever)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _flag(prefix: str, name: str) -> str:
    return "--" + (prefix + name).replace("_", "-")


def add_arguments(parser: argparse.ArgumentParser, cls, prefix: str = "") -> None:
    """One flag per field of `cls` (nested settings dataclasses get `name-` prefixes)."""
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(f.default_factory if f.default_factory is not dataclasses.MISSING else None):
            add_arguments(parser, f.default_factory, prefix + f.name + "_")
            continue
        meta = f.metadata
        if "help" not in meta:
            continue
        rng = ""
        if meta["lo"] is not None or meta["hi"] is not None:
            rng = f" [{meta['lo']}, {meta['hi']}]"
        parser.add_argument(
            _flag(prefix, f.name),
            dest=prefix + f.name,
            type=finite_float if isinstance(f.default, float) else type(f.default),
            default=None,
            choices=meta["choices"],
            help=f"{meta['help']}{rng} (default {f.default})",
        )


def from_arguments(args: argparse.Namespace, cls, prefix: str = ""):
    """Build `cls` from parsed flags (unset flags keep their defaults), checking ranges and
    choices."""
    kw = {}
    for f in dataclasses.fields(cls):
        factory = f.default_factory if f.default_factory is not dataclasses.MISSING else None
        if dataclasses.is_dataclass(factory):
            kw[f.name] = from_arguments(args, factory, prefix + f.name + "_")
            continue
        value = getattr(args, prefix + f.name, None)
        if value is None:
            continue
        lo, hi = f.metadata.get("lo"), f.metadata.get("hi")
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise UserError(f"{_flag(prefix, f.name)} must be in [{lo}, {hi}], got {value}")
        # argparse checks choices on the command line; the API's keywords arrive here unchecked
        choices = f.metadata.get("choices")
        if choices is not None and value not in choices:
            raise UserError(f"{_flag(prefix, f.name)} must be one of {', '.join(map(str, choices))}"
                            f", got {value!r}")
        kw[f.name] = value
    return cls(**kw)
