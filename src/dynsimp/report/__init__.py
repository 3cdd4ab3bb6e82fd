"""Reporting: tables, LaTeX, figures and HTML for people to read.

The package is callable: ``dynsimp.report(MODEL, goal=...)`` is
:func:`dynsimp.report.html.report`, which builds the self-contained HTML page of an arm (the
package keeps its modules, so ``dynsimp.report.html`` and ``dynsimp.report.tables`` still work).

Example:
    >>> import dynsimp
    >>> page = dynsimp.report(dynsimp.models.planar2r(), samples=200)
    >>> page.html.count('data-element="i_21"')
    1
"""

from __future__ import annotations

import sys
import types


class _CallableModule(types.ModuleType):
    """This package, callable as :func:`dynsimp.report.html.report`."""

    def __call__(self, *args, **kwargs):
        from .html import report

        return report(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
