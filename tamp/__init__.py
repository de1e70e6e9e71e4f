"""A PDDL planner whose forward search can ask Python attachments about the world.

Importing ``tamp`` also makes ``OneshotPlanner(name="tamp")`` available in
unified-planning, without importing unified-planning (0.7 s, which ``tamp solve`` must
not pay).  UP 1.3 discovers no engines through entry points: each ``Factory`` is built
from the table ``DEFAULT_ENGINES`` in ``unified_planning.engines.factory`` when UP's
first environment is made.  So we add our row to that table as soon as the module
exists: at once if UP is loaded already (and to the global factory if that was built
before us), else from a one-shot import hook that waits for that module and then
removes itself.  The factory imports ``tamp.up_engine`` only when it is built.
"""

from __future__ import annotations

import sys
from types import ModuleType
from typing import Any

__version__ = "0.1.0"

UP_ENGINE_NAME = "tamp"
_UP_ENGINE = ("tamp.up_engine", "TampEngine")
_UP_FACTORY_MODULE = "unified_planning.engines.factory"


def _add_to_factory_table(factory_module: ModuleType) -> None:
    """Every ``Factory`` built from now on offers the engine (last in the preference list)."""
    factory_module.DEFAULT_ENGINES.setdefault(UP_ENGINE_NAME, _UP_ENGINE)
    preferences = factory_module.DEFAULT_ENGINES_PREFERENCE_LIST
    if UP_ENGINE_NAME not in preferences:
        preferences.append(UP_ENGINE_NAME)


def _add_to_global_factory() -> None:
    """The global environment's factory, if it was built before ``import tamp``."""
    environment_module = sys.modules.get("unified_planning.environment")
    environment = getattr(environment_module, "GLOBAL_ENVIRONMENT", None)
    if environment is not None and UP_ENGINE_NAME not in environment.factory.engines:
        environment.factory.add_engine(UP_ENGINE_NAME, *_UP_ENGINE)


class _RegisteringLoader:
    """Runs the real loader of UP's factory module, then adds our row to its table."""

    def __init__(self, loader: Any) -> None:
        self._loader = loader

    def __getattr__(self, name: str) -> Any:  # get_source, get_filename, ... as the real loader
        return getattr(self._loader, name)

    def create_module(self, spec: Any) -> ModuleType | None:
        return self._loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        module.__loader__ = self._loader  # the module should not keep seeing the wrapper
        if module.__spec__ is not None:
            module.__spec__.loader = self._loader
        self._loader.exec_module(module)
        _add_to_factory_table(module)


class _FactoryImportWatcher:
    """A ``sys.meta_path`` entry that only answers for UP's factory module, once."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name != _UP_FACTORY_MODULE:
            return None
        self.remove()
        for finder in sys.meta_path:
            find_spec = getattr(finder, "find_spec", None)
            spec = find_spec(name, path, target) if find_spec is not None else None
            if spec is not None:
                if spec.loader is not None and hasattr(spec.loader, "exec_module"):
                    spec.loader = _RegisteringLoader(spec.loader)
                return spec
        return None

    def remove(self) -> None:
        if self in sys.meta_path:
            sys.meta_path.remove(self)


def _register_with_unified_planning() -> None:
    factory_module = sys.modules.get(_UP_FACTORY_MODULE)
    if factory_module is not None:
        _add_to_factory_table(factory_module)
        _add_to_global_factory()
    elif not any(isinstance(finder, _FactoryImportWatcher) for finder in sys.meta_path):
        sys.meta_path.insert(0, _FactoryImportWatcher())


_register_with_unified_planning()
