"""Packages that are also functions: ``dynsimp.codegen(...)`` and ``dynsimp.report(...)``.

Importing a submodule (``dynsimp.report.html``) binds the package to its name in ``dynsimp``, so
a function of the same name would be hidden; instead the package itself answers a call.
"""

from __future__ import annotations

import importlib
import sys
import types


class CallablePackage(types.ModuleType):
    """A package whose call is its main function, named in ``__call_target__``
    (``"module:function"``, imported on the first call)."""

    __call_target__ = ""

    def __call__(self, *args, **kwargs):
        module, _, function = self.__call_target__.partition(":")
        return getattr(importlib.import_module(module), function)(*args, **kwargs)


def make_callable(package: str, target: str) -> None:
    """Make the (already imported) ``package`` callable as ``target`` (``"module:function"``)."""
    module = sys.modules[package]
    module.__class__ = CallablePackage
    module.__call_target__ = target
