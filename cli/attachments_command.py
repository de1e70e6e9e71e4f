"""``tamp attachments``: what attachment packages are registered, and what they offer."""

from __future__ import annotations

import argparse
import json
import sys

from cli.arguments import options_of
from cli.errors import reported_errors
from cli.exit_codes import INPUT_ERROR


DESCRIPTION = """\
List registered attachments: name, kind, arity, origin and first docstring line.

Packages register through the 'tamp.attachments' entry-point group; a domain names an
attachment in its (:modules ...) section by the NAME shown here."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.add_argument("--attachments", dest="attachment_sources", action="append", default=[],
                        metavar="FILE_OR_MODULE", help="Also load packages from these Python files or modules.")
    parser.add_argument("--json", dest="as_json", action="store_true", help="Print a JSON list instead of a table.")
    parser.add_argument("--debug", action="store_true", help="Show a traceback for errors.")


def run(arguments: argparse.Namespace) -> None:
    list_attachments(**options_of(arguments))


def list_attachments(attachment_sources: tuple[str, ...], as_json: bool, debug: bool) -> None:
    from tamp.registry import discover

    with reported_errors(debug):
        registry = discover(attachment_sources)
        failures = registry.load_all(strict=False)
        rows = [{"name": a.name, "kind": a.kind, "arity": a.arity, "origin": a.origin, "summary": a.summary}
                for a in sorted(registry.attachments.values(), key=lambda a: a.name)]
        packages = {a.package.name: a.package for a in registry.attachments.values() if a.package is not None}
        options = [{"package": name, "option": option, "description": text}
                   for name, package in sorted(packages.items()) for option, text in package.options.items()]
        _print_rows(rows, as_json, options)
        for failure in failures:  # the working packages are listed; the broken ones fail the command
            print(f"error: {failure}", file=sys.stderr)
        if failures:
            sys.exit(INPUT_ERROR)


def _print_rows(rows: list[dict], as_json: bool, options: list[dict]) -> None:
    if as_json:
        print(json.dumps(rows + [{"name": f"{option['package']}:{option['option']}", "kind": "option",
                                  **option} for option in options], indent=2))
        return
    if not rows:
        print("No attachments registered.")
        return
    headers = ("NAME", "KIND", "ARITY", "ORIGIN", "DESCRIPTION")
    table = [(r["name"], r["kind"], "?" if r["arity"] is None else str(r["arity"]), r["origin"], r["summary"])
             for r in rows]
    widths = [max(len(h), *(len(row[i]) for row in table)) for i, h in enumerate(headers[:-1])]
    print("  ".join(h.ljust(w) for h, w in zip(headers, widths)) + "  " + headers[-1])
    for row in table:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)) + "  " + row[-1])
    if options:
        print("\nOptions (tamp solve --option NAME=VALUE):")
        for option in options:
            print(f"  {option['package']}: {option['option']} -- {option['description']}")
