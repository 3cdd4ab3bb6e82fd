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

from .._callable import make_callable
from .notebook import register_ipython

register_ipython()  # in IPython: the results' notebook views, by class name (dynsimp.report.notebook)
make_callable(__name__, "dynsimp.report.html:report")  # dynsimp.report(...) is report.html.report(...)
