"""Finding attachment packages: the ``tamp.attachments`` entry-point group, files and modules.

A distribution registers a package with an entry point whose value is a module (or a
``module:object``) holding an ``AttachmentPackage``; the built-in packages register the
same way in this project's pyproject.toml.  A user can also name a Python file or module
on the command line (``--attachments``), which needs no installation.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from dataclasses import dataclass, field
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from types import ModuleType
from typing import Any

from tamp.attachment import Attachment, AttachmentPackage
from tamp.sexpr import InputError

ENTRY_POINT_GROUP = "tamp.attachments"


@dataclass
class Registry:
    packages: dict[str, AttachmentPackage] = field(default_factory=dict)
    attachments: dict[str, Attachment] = field(default_factory=dict)
    sources: set[str] = field(default_factory=set)  # files (resolved) and modules loaded by add_source
    pending: dict[str, EntryPoint] = field(default_factory=dict)  # entry points not imported yet

    def find(self, name: str) -> Attachment | None:
        """The attachment called ``name``, importing only the package it names if needed.

        Entry points are imported lazily so that a run using one package does not pay for
        importing the others (the robot package pulls in PyBullet, FCL and OMPL), and a
        broken package does not stop runs that do not use it.
        """
        if name not in self.attachments:
            package_name = name.partition(".")[0]
            if package_name in self.pending:
                self._load_entry_point(self.pending.pop(package_name))
        if name not in self.attachments and self.pending:
            self.load_all()  # a package whose entry point is named differently from the package
        return self.attachments.get(name)

    def load_all(self, strict: bool = True) -> list[str]:
        """Import every pending entry point; with ``strict`` False, collect failures instead."""
        failures = []
        for entry_name in sorted(self.pending):
            entry = self.pending.pop(entry_name)
            try:
                self._load_entry_point(entry)
            except InputError as error:
                if strict:
                    raise
                failures.append(str(error))
        return failures

    def _load_entry_point(self, entry: EntryPoint) -> None:
        origin = f"entry point '{entry.name}'" + (f" of {entry.dist.name}" if entry.dist else "")
        try:
            loaded = entry.load()
        except Exception as error:
            raise InputError(f"attachment package {origin} ({entry.value}) failed to load: "
                             f"{type(error).__name__}: {error}") from error
        packages = _packages_in(loaded)
        if not packages:
            raise InputError(f"attachment package {origin} ({entry.value}) holds no AttachmentPackage")
        for package in packages:
            self.add_package(package, origin)

    def add_package(self, package: AttachmentPackage, origin: str) -> None:
        if package.name in self.packages and self.packages[package.name] is not package:
            raise InputError(f"two attachment packages are named '{package.name}' "
                             f"({self.packages[package.name].origin} and {origin})")
        package.origin = package.origin or origin
        self.packages[package.name] = package
        for name, attachment in package.attachments.items():
            self.attachments[name] = Attachment(**{**attachment.__dict__, "origin": package.origin})

    def add_source(self, source: str) -> None:
        """Load a ``--attachments`` argument: a path to a .py file or an importable module name.

        The same file or module named twice (``pkg.py`` and ``./pkg.py``) is loaded once.
        """
        key = str(Path(source).resolve()) if source.endswith(".py") or Path(source).exists() else source
        if key in self.sources:
            return
        module = _load_source(source)
        packages = _packages_in(module)
        if not packages:
            raise InputError(f"--attachments {source}: no AttachmentPackage found in it "
                             f"(define one with tamp.attachment.AttachmentPackage)")
        for package in packages:
            self.add_package(package, source)
        self.sources.add(key)


def _load_source(source: str) -> ModuleType:
    path = Path(source)
    if source.endswith(".py") or path.exists():
        if not path.is_file():
            raise InputError(f"--attachments {source}: no such file")
        name = f"tamp_user_attachments_{abs(hash(path.resolve()))}"
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise InputError(f"--attachments {source}: cannot be loaded as Python")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as error:
            raise InputError(f"--attachments {source}: loading it raised {type(error).__name__}: {error}") from error
        return module
    try:
        return importlib.import_module(source)
    except ImportError as error:
        raise InputError(f"--attachments {source}: not a file and not an importable module ({error})") from None
    except Exception as error:  # the user's module failed while importing: their input, not our bug
        raise InputError(f"--attachments {source}: importing it raised {type(error).__name__}: {error}") from error


def _packages_in(obj: Any) -> list[AttachmentPackage]:
    if isinstance(obj, AttachmentPackage):
        return [obj]
    if isinstance(obj, ModuleType):
        return [value for value in vars(obj).values() if isinstance(value, AttachmentPackage)]
    return []


def discover(sources: tuple[str, ...] = ()) -> Registry:
    """The packages of the entry-point group (imported when first needed), then ``sources``."""
    registry = Registry()
    for entry in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        registry.pending.setdefault(entry.name, entry)
    for source in sources:
        registry.add_source(source)
    return registry


def resolve_python_path(path: str) -> tuple[Any, str]:
    """``package.module:callable`` -> (the callable, its origin)."""
    module_name, _, attribute = path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise InputError(f"attachment {path}: cannot import module '{module_name}' ({error})") from None
    except Exception as error:
        raise InputError(f"attachment {path}: importing module '{module_name}' raised "
                         f"{type(error).__name__}: {error}") from error
    target: Any = module
    for part in attribute.split("."):
        target = getattr(target, part, None)
        if target is None:
            raise InputError(f"attachment {path}: module '{module_name}' has no '{attribute}'")
    if not callable(target):
        raise InputError(f"attachment {path}: '{attribute}' is not callable")
    return target, f"module {module_name}"
