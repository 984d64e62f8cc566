"""Package exports imported on first use (PEP 562), so that importing one sub-package
(the floor, say) does not import the whole package and its heavy dependencies.

A package's ``__init__`` names what it exports and where each name is defined::

    __getattr__, __dir__, __all__ = lazy_exports(__name__, {"perceive": "...pipeline"})
"""

from __future__ import annotations

import importlib
import sys

__all__ = ["lazy_exports"]


def lazy_exports(package: str, exports: dict):
    """``(__getattr__, __dir__, __all__)`` for a package whose public names live in its
    modules: ``exports`` maps each name to the dotted module that defines it."""
    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(exports[name]), name)
            setattr(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(exports))

    return __getattr__, __dir__, sorted(exports)
