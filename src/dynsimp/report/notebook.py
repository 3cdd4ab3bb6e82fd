"""Notebook views of analyses and designs, registered from the reporting side.

The result classes (:class:`dynsimp.analysis.Analysis`, :class:`dynsimp.synthesis.SimplifyResult`)
live below :mod:`dynsimp.report` and do not import it. Their HTML and Markdown views are attached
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

import sys
from typing import Any

#: (module, class, format, view) of every notebook view; the views are this module's functions.
VIEWS = (
    ("dynsimp.analysis.result", "Analysis", "text/html", "analysis_html"),
    ("dynsimp.analysis.result", "Analysis", "text/markdown", "analysis_markdown"),
    ("dynsimp.synthesis.simplify", "SimplifyResult", "text/html", "result_html"),
    ("dynsimp.synthesis.simplify", "SimplifyResult", "text/markdown", "result_markdown"),
    ("dynsimp.model", "Robot", "text/html", "robot_html"),
    ("dynsimp.loops.robot", "ClosedLoopRobot", "text/html", "robot_html"),
    ("dynsimp.analysis.closed_loop", "LoopAnalysis", "text/html", "loop_analysis_html"),
    ("dynsimp.synthesis.closed_loop", "LoopSimplifyResult", "text/html", "loop_result_html"),
    ("dynsimp.synthesis.price", "Price", "text/html", "price_html"),
)
#: The method of each format.
METHOD = {"text/html": "_repr_html_", "text/markdown": "_repr_markdown_"}


def analysis_html(analysis: Any) -> str:
    """Notebook display of an analysis: the report's dependence grid and MathML formulas."""
    from .html import analysis_html as render

    return render(analysis)


def analysis_markdown(analysis: Any) -> str:
    from .markdown import analysis_markdown as render

    return render(analysis)


def result_html(result: Any) -> str:
    """Notebook display of a design: the report's design section (conditions, changes, drawings)."""
    from .html import result_fragment

    return result_fragment(result)


def result_markdown(result: Any) -> str:
    from .markdown import result_markdown as render

    return render(result)


def robot_html(robot: Any) -> str:
    """Notebook display of an arm (serial or closed-loop): its tables and drawing."""
    from .html import robot_fragment

    return robot_fragment(robot)


def loop_analysis_html(analysis: Any) -> str:
    """Notebook display of a closed-loop analysis: the page's table of the reduced elements."""
    from .loop_html import analysis_fragment

    return analysis_fragment(analysis)


def loop_result_html(result: Any) -> str:
    """Notebook display of a closed-loop design: the page's summary and design section."""
    from .loop_html import result_fragment

    return result_fragment(result)


def price_html(price: Any) -> str:
    """Notebook display of a design's price: its table and torque figure."""
    from .html import price_fragment

    return price_fragment(price)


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
    for module, name, kind, view in VIEWS:
        if kind in formatters:
            formatters[kind].for_type_by_name(module, name, globals()[view])
    return True
