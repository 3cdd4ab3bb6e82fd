"""Notebook views of arms, analyses, designs and prices, registered from the reporting side.

The classes (:class:`dynsimp.model.Robot`, :class:`dynsimp.loops.ClosedLoopRobot`,
:class:`dynsimp.analysis.Analysis`, :class:`dynsimp.analysis.closed_loop.LoopAnalysis`,
:class:`dynsimp.synthesis.SimplifyResult`, the closed-loop ``LoopSimplifyResult`` and
:class:`dynsimp.synthesis.price.Price`: :data:`VIEWS`) live below :mod:`dynsimp.report` and do
not import it. Their HTML and Markdown views are attached
from here instead, as sympy's ``init_printing`` registers its printers from the printing side:

* :func:`register_ipython` registers the views with a running IPython by the classes' *names*
  (``for_type_by_name``), so nothing is imported until a result is displayed (``import dynsimp``
  imports :mod:`dynsimp.report`, which calls it, when IPython is loaded);
* :mod:`dynsimp.report.html`, the renderer, gives the classes ``_repr_html_`` and
  ``_repr_markdown_`` when it is imported (:func:`dynsimp.report.html.attach_views`), for other
  front ends. It is not done on ``import dynsimp.report``: ``dynsimp info`` would then load the
  symbolic and convex-programming libraries it does not use.

``_repr_latex_`` needs nothing from :mod:`dynsimp.report` and stays on the classes.

Example:
    >>> import dynsimp
    >>> import dynsimp.report.html  # attaches the views
    >>> analysis = dynsimp.analyze(dynsimp.models.planar2r())
    >>> "<math" in analysis._repr_html_(), analysis._repr_markdown_().count("\\n| $") > 0
    (True, True)
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any

#: (module, class, format, view) of every notebook view; a view is named ``module:function`` and
#: looked up when first used, so this module imports no renderer (they import it: no cycle).
VIEWS = (
    ("dynsimp.analysis.result", "Analysis", "text/html", "dynsimp.report.html:analysis_html"),
    ("dynsimp.analysis.result", "Analysis", "text/markdown", "dynsimp.report.markdown:analysis_markdown"),
    ("dynsimp.synthesis.simplify", "SimplifyResult", "text/html", "dynsimp.report.html:result_fragment"),
    ("dynsimp.synthesis.simplify", "SimplifyResult", "text/markdown", "dynsimp.report.markdown:result_markdown"),
    ("dynsimp.model", "Robot", "text/html", "dynsimp.report.html:robot_fragment"),
    ("dynsimp.loops.robot", "ClosedLoopRobot", "text/html", "dynsimp.report.html:robot_fragment"),
    ("dynsimp.analysis.closed_loop", "LoopAnalysis", "text/html", "dynsimp.report.loop_html:analysis_fragment"),
    ("dynsimp.synthesis.closed_loop", "LoopSimplifyResult", "text/html", "dynsimp.report.loop_html:result_fragment"),
    ("dynsimp.synthesis.price", "Price", "text/html", "dynsimp.report.html:price_fragment"),
)
#: The method of each format.
METHOD = {"text/html": "_repr_html_", "text/markdown": "_repr_markdown_"}


def view(target: str) -> Callable[[Any], str]:
    """The function ``module:function`` names, imported on its first call.

    Example:
        >>> import dynsimp
        >>> "<table" in view("dynsimp.report.html:robot_fragment")(dynsimp.models.planar2r())
        True
    """
    module, function = target.split(":")

    def show(obj: Any) -> str:
        return getattr(importlib.import_module(module), function)(obj)

    show.__name__ = function
    show.__doc__ = f"Notebook view: :func:`{module}.{function}`."
    return show


def register_ipython() -> bool:
    """Register the views with the running IPython shell by class name; whether there was one.

    Example:
        >>> register_ipython()  # no IPython shell in a plain interpreter
        False
    """
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    if shell is None:
        return False
    formatters = shell.display_formatter.formatters
    for module, name, kind, target in VIEWS:
        if kind in formatters:
            formatters[kind].for_type_by_name(module, name, view(target))
    return True
