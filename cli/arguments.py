"""Argument types and the usage error of the ``tamp`` commands, on the standard library's argparse.

argparse rather than a third-party parser: ``tamp solve`` on a small problem must start
as fast as pyperplan, and argparse is what the translator already imports.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any


class UsageError(Exception):
    """Bad options found after parsing (a combination, an unknown name in a list): exit 2 with
    the command's usage line, as argparse does for what it finds itself."""


class HelpFormatter(argparse.HelpFormatter):
    """Descriptions and epilogs keep their paragraphs (argparse's own joins them into one);
    everything is wrapped to 100 columns, never inside a hyphenated name (hff-nopref)."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=32, width=100)

    def _split_lines(self, text: str, width: int) -> list[str]:
        import textwrap

        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        import textwrap

        return "\n\n".join(textwrap.fill(" ".join(paragraph.split()), width, initial_indent=indent,
                                         subsequent_indent=indent) for paragraph in text.split("\n\n"))


def seconds(text: str) -> float:
    """A finite number of seconds >= 0 (``float`` alone lets nan and inf through)."""
    try:
        number = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds") from None
    if not math.isfinite(number) or number < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number of seconds >= 0, got '{text}'")
    return number


def integer_at_least(lowest: int) -> Callable[[str], int]:
    return _at_least(int, lowest, "integer")


def number_at_least(lowest: float) -> Callable[[str], float]:
    return _at_least(float, lowest, "number")


def _at_least(kind: Callable[[str], float], lowest: float, noun: str) -> Callable[[str], float]:
    """An argument type: a finite value of ``kind`` that is at least ``lowest``."""
    def convert(text: str) -> float:
        try:
            number = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a valid {noun}") from None
        if not math.isfinite(number) or number < lowest:
            raise argparse.ArgumentTypeError(f"expected {noun} >= {lowest:g}, got '{text}'")
        return number

    convert.__name__ = noun
    return convert


def folder_path(text: str) -> Path:
    """A folder's path; it need not exist yet, but it must not be a file."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' is a file")
    return path


def existing_folder(text: str) -> Path:
    path = Path(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' is not a folder" if path.exists() else f"'{text}' does not exist")
    return path


def options_of(arguments: argparse.Namespace) -> dict[str, Any]:
    """The parsed options as the keyword arguments of the command's function: every
    destination but the command's name, a repeatable option's values as a tuple."""
    return {name: tuple(value) if isinstance(value, list) else value
            for name, value in vars(arguments).items() if name != "command"}


def choices_help(table: dict) -> str:
    """The help line of a strategy chosen by name: "name: what it is; ..." from its registry."""
    return "; ".join(f"{name}: {text}" for name, (_, text) in table.items())
