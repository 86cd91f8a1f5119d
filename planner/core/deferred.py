"""Modules a dependency imports but never uses on our paths, imported only when first used."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from types import ModuleType
from typing import Any


def _real(name: str, stand_in: ModuleType) -> ModuleType:
    if sys.modules.get(name) is stand_in:
        del sys.modules[name]
    return importlib.import_module(name)


class _Deferred(ModuleType):
    """Stands in for a module until one of its attributes is read, then imports the real one."""

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):  # import machinery probing (__path__, __spec__, ...)
            raise AttributeError(attr)
        return getattr(_real(self.__name__, self), attr)


def _forward(name: str, stand_in: ModuleType, attr: str) -> Callable[..., Any]:
    def call(*args: Any, **kwargs: Any) -> Any:
        return getattr(_real(name, stand_in), attr)(*args, **kwargs)

    call.__name__ = attr
    return call


@contextmanager
def deferred(name: str, callables: tuple[str, ...] = ()) -> Iterator[None]:
    """Within the block, importing module ``name`` binds a stand-in that imports the real
    module on first use; afterwards ``name`` imports normally.

    For dependencies that import a slow module at import time only for helpers this package
    never calls (toppra imports matplotlib.pyplot for its plots, meshcat IPython.display for
    its notebook cells). ``callables`` are names the dependency takes from the module at
    import time (``from name import f``): they become functions that call the real one.
    A module already imported is left alone. A submodule's package that is not imported yet
    (``matplotlib`` for ``matplotlib.pyplot``) gets a stand-in too, holding the submodule's:
    ``import matplotlib.pyplot as plt`` would otherwise import the package for real.
    """
    if name in sys.modules:
        yield
        return
    parent, _, child = name.rpartition(".")
    with deferred(parent) if parent else nullcontext():
        stand_in = _Deferred(name)
        for attr in callables:
            setattr(stand_in, attr, _forward(name, stand_in, attr))
        if parent and isinstance(sys.modules.get(parent), _Deferred):
            setattr(sys.modules[parent], child, stand_in)
        sys.modules[name] = stand_in
        try:
            yield
        finally:
            if sys.modules.get(name) is stand_in:
                del sys.modules[name]
