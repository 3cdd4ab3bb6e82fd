"""The pieces every report page shares: its style sheet, escaping, HTML tables and the
:class:`Report` a page is returned as (:mod:`dynsimp.report.html` for serial arms,
:mod:`dynsimp.report.loop_html` for closed-loop ones).

Example:
    >>> _table(["a"], [["1"]])
    '<table><thead><tr><th class="text">a</th></tr></thead><tbody><tr><td class="text">1</td></tr></tbody></table>'
"""

from __future__ import annotations

import hashlib
import html
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

STYLE = """
.dynsimp { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif;
  color: #1b1b1b; line-height: 1.45; }
body.dynsimp { max-width: 1100px; margin: 0 auto; padding: 1.5rem 2rem 3rem; }
.dynsimp h1 { font-size: 1.7rem; margin: 0 0 .3rem; }
.dynsimp h2 { font-size: 1.3rem; border-bottom: 2px solid #d0d7de; padding-bottom: .2rem; margin-top: 2.2rem; }
.dynsimp h3 { font-size: 1.05rem; margin: 1.4rem 0 .4rem; }
.dynsimp p.note, .dynsimp span.note, .dynsimp figcaption { color: #555; font-size: .9rem; }
.dynsimp table { border-collapse: collapse; margin: .5rem 0 1rem; font-size: .88rem; }
.dynsimp th, .dynsimp td { border: 1px solid #d0d7de; padding: .2rem .55rem; text-align: right; }
.dynsimp th { background: #f3f5f7; }
.dynsimp td.text, .dynsimp th.text { text-align: left; }
.dynsimp .formula { display: flex; align-items: baseline; gap: .8rem; padding: .2rem 0; break-inside: avoid;
  min-width: 0; }
.dynsimp .formula .tag { flex: 0 0 auto; min-width: 7.5rem; text-align: center; }
.dynsimp .formula math[display="block"] { margin: 0; }
.dynsimp .formula math { font-size: 1.05rem; }
.dynsimp .equation { display: flex; align-items: baseline; gap: .3em; flex: 1 1 auto; min-width: 0; }
.dynsimp .equation .lhs { flex: 0 0 auto; }
.dynsimp .equation .terms { display: flex; flex-wrap: wrap; align-items: baseline; column-gap: .3em; row-gap: .3em;
  min-width: 0; }
.dynsimp .equation .terms math { white-space: nowrap; }
.dynsimp td .formula { display: block; }
.dynsimp .summary { border: 2px solid #d0d7de; border-radius: .5rem; padding: .4rem 1rem .2rem; margin: .6rem 0 1rem;
  background: #fbfcfd; }
.dynsimp .summary p.verdict { font-size: 1.08rem; margin: .3rem 0; }
.dynsimp .summary ul.numbers { margin: .3rem 0 .4rem; padding-left: 1.2rem; }
.dynsimp .summary p.reason { margin: .3rem 0; font-size: .92rem; }
.dynsimp .summary ul.numbers li { margin: .15rem 0; }
.dynsimp .summary ul.fixes { margin: .1rem 0 .4rem; padding-left: 1.2rem; font-size: .92rem; }
.dynsimp .summary p.fixes-head { margin: .3rem 0 0; font-weight: 600; }
.dynsimp .legend { display: flex; flex-wrap: wrap; gap: .3rem 1.1rem; font-size: .85rem; margin: .4rem 0; }
.dynsimp .legend .key { display: inline-flex; align-items: center; gap: .35rem; }
.dynsimp .legend .key i { display: inline-block; width: 1.4rem; height: .55rem; border-radius: .15rem; }
.dynsimp .beside { display: flex; flex-wrap: wrap; gap: 0 1.5rem; align-items: flex-start; }
.dynsimp .beside > div { min-width: 0; max-width: 100%; }
.dynsimp table { max-width: 100%; }
.dynsimp .tag { display: inline-block; padding: 0 .45rem; border-radius: .6rem; font-size: .8rem; }
.dynsimp .zero { background: #d3f9d8; } .dynsimp .constant { background: #d0ebff; }
.dynsimp .varying { background: #ffec99; }
.dynsimp .grid td.dep { background: #343a40; color: white; }
.dynsimp .grid td.nodep { background: #f8f9fa; color: #adb5bd; }
.dynsimp .grid td { text-align: center; min-width: 2.2rem; }
.dynsimp .sweeps { display: flex; flex-wrap: wrap; gap: .6rem; }
.dynsimp figure { margin: .4rem 0; break-inside: avoid; }
.dynsimp svg { max-width: 100%; height: auto; }
.dynsimp .ok { color: #2b8a3e; font-weight: 600; } .dynsimp .bad { color: #c92a2a; font-weight: 600; }
.dynsimp nav ol { columns: 2; font-size: .92rem; }
.dynsimp code { font-size: .85rem; background: #f3f5f7; padding: 0 .2rem; word-break: break-all; }
@page { size: A4; margin: 14mm; }
@media print {
  body.dynsimp { max-width: none; padding: 0; font-size: 10pt; }
  .dynsimp nav { display: none; }
  .dynsimp h2 { break-after: avoid; }
  .dynsimp h3 { break-after: avoid; }
  .dynsimp table, .dynsimp figure, .dynsimp .formula { break-inside: avoid; }
  .dynsimp .formula math { font-size: 9pt; }
  .dynsimp .sweeps figure { width: 48%; }
  .dynsimp a { color: inherit; text-decoration: none; }
  .dynsimp .grid td.dep, .dynsimp .tag, .dynsimp th { print-color-adjust: exact; -webkit-print-color-adjust: exact; }
}
"""


# --- small helpers -----------------------------------------------------------------------------


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _table(head: list[str] | None, rows: list[list[str]], text_columns: int = 1, cls: str = "") -> str:
    """An HTML table; the first ``text_columns`` columns are left-aligned text, cells are HTML."""
    klass = f' class="{cls}"' if cls else ""
    out = [f"<table{klass}>"]
    if head:
        out.append("<thead><tr>")
        out += [f'<th class="text">{h}</th>' if i < text_columns else f"<th>{h}</th>" for i, h in enumerate(head)]
        out.append("</tr></thead>")
    out.append("<tbody>")
    for row in rows:
        cells = [f'<td class="text">{c}</td>' if i < text_columns else f"<td>{c}</td>" for i, c in enumerate(row)]
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def file_identity(model: Any) -> tuple[str, str] | None:
    """What a page was made from and its SHA-256 when ``model`` names a file or a built-in
    model; ``None`` otherwise (an arm given in Python).

    Example:
        >>> file_identity("planar2r")[0]
        'built-in model planar2r (planar2r.yaml)'
    """
    from ..io import builtin

    if isinstance(model, (str, Path)):
        path = Path(model)
        if path.exists():
            return str(path), hashlib.sha256(path.read_bytes()).hexdigest()
        if str(model) in builtin.names():
            file = builtin.path(str(model))
            return f"built-in model {model} ({file.name})", hashlib.sha256(file.read_bytes()).hexdigest()
    return None


def data_identity(data: dict) -> tuple[str, str]:
    """What a page was made from and its SHA-256 for an arm given in Python: the hash of its
    model-file ``data`` (keys sorted, so equal data hash alike)."""
    text = json.dumps(data, sort_keys=True, default=float)
    return "model given in Python (hash of its model-file data)", hashlib.sha256(text.encode()).hexdigest()


def page_html(
    sections: list[tuple[str, str, str]],
    *,
    name: str,
    note: str,
    goal: str | None,
    opening: str,
    command: str,
    source: tuple[str, str],
) -> str:
    """The whole page of the arm ``name``: its header (``note``, HTML, then the version), the
    ``opening`` summary, a table of contents and the ``sections`` (key, title, HTML content), the
    last of them how the page was made (``command``, ``source``: the input and its SHA-256).

    Example:
        >>> page = page_html([("arm", "The arm", "<p>x</p>")], name="a<b", note="2 joints", goal=None,
        ...                  opening="", command="dynsimp.report('a')", source=("a.yaml", "00"))
        >>> page.startswith("<!DOCTYPE html>"), "<title>a&lt;b — dynsimp report</title>" in page
        (True, True)
    """
    from .._version import __version__

    provenance = _table(
        None,
        [["dynsimp version", _e(__version__)], ["command", f"<code>{_e(command)}</code>"],
         ["input", _e(source[0])], ["input SHA-256", f"<code>{source[1]}</code>"],
         ["written", _e(time.strftime("%Y-%m-%d %H:%M:%S %Z"))]],
        text_columns=2,
    )  # fmt: skip
    sections = [*sections, ("provenance", "How this page was made", provenance)]
    nav = "".join(f'<li><a href="#{key}">{_e(title)}</a></li>' for key, title, _ in sections)
    body = "".join(f'<section id="{key}"><h2>{_e(title)}</h2>{content}</section>' for key, title, content in sections)
    title = f"{name} — dynsimp report" + (f" ({goal})" if goal is not None else "")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f'<meta name="generator" content="dynsimp {_e(__version__)}">'
        f"<title>{_e(title)}</title><style>{STYLE}</style></head>"
        f'<body class="dynsimp"><header><h1>{_e(name)}</h1><p class="note">{note}; dynsimp {_e(__version__)}</p>'
        f"</header>{opening}<nav><ol>{nav}</ol></nav>{body}</body></html>\n"
    )


@dataclass
class Report:
    """A written report: its ``html`` text, where it was written (``path``), what it shows and
    how long each part took (``seconds``)."""

    html: str
    robot: Any  # a Robot or a ClosedLoopRobot
    analysis: Any
    result: Any = None
    path: Path | None = None
    seconds: dict[str, float] = field(default_factory=dict)

    def save(self, path, overwrite: bool = False) -> Path:
        """Write the page (atomically; a symbolic link at ``path`` is refused); an existing
        file is kept unless ``overwrite``."""
        from ..io.outputs import write_output

        path = Path(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} exists; pass overwrite=True (CLI: --force) to replace it")
        write_output(path, self.html, force=overwrite)
        self.path = path
        return path

    def _repr_html_(self) -> str:
        # the page in an isolated frame, so its styles stay inside it
        return f'<iframe srcdoc="{_e(self.html)}" style="width:100%;height:720px;border:1px solid #ccc"></iframe>'
