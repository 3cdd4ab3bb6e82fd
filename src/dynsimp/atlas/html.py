"""``dynsimp atlas show DB --html atlas.html``: one self-contained page of an atlas.

The page holds the results as JSON data (never as markup: every text goes in with
``textContent``), a filter by goal, freedom and verdict, and per architecture a drawing of the
arm at ``q = 0`` (an isometric projection of its joint points and axes, made here), its DH table,
its verdict with certificate or its price, and its design. Nothing is loaded from elsewhere.

Example:
    >>> from dynsimp.atlas.space import Architecture
    >>> from dynsimp.atlas.task import Settings
    >>> pts = drawing(Architecture.parse("R+a R0a"), Settings())
    >>> len(pts["links"]), len(pts["axes"])
    (3, 2)
"""

from __future__ import annotations

import html
import json
import math

import numpy as np

from .space import Architecture
from .task import Settings, build_robot

__all__ = ["atlas_page", "drawing"]


def _project(p: np.ndarray) -> list[float]:
    """Isometric: x to the lower right, y to the lower left, z up (screen y grows downwards)."""
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    return [round(float((p[0] - p[1]) * c), 5), round(float(-p[2] + (p[0] + p[1]) * s), 5)]


def drawing(arch: Architecture, settings: Settings) -> dict:
    """``{"links": [[x, y], ...], "axes": [[[x0, y0], [x1, y1], kind], ...]}``: the polyline
    through the base, each joint's point and each frame origin, and a short stroke along each
    joint axis, projected."""
    robot = build_robot(arch, settings)
    pose = robot.base.matrix
    points, axes = [pose[:3, 3]], []
    half = 0.15 * settings.reach
    for joint, (pre, axis, post) in zip(robot.joints, robot.placements, strict=True):
        at = pose @ pre
        centre, direction = at[:3, 3], at[:3, :3] @ axis
        points.append(centre)
        axes.append([_project(centre - half * direction), _project(centre + half * direction), joint.type[0].upper()])
        pose = at @ post
        points.append(pose[:3, 3])
    kept = [points[0]]
    for p in points[1:]:
        if np.linalg.norm(p - kept[-1]) > 1e-12:
            kept.append(p)
    return {"links": [_project(p) for p in kept], "axes": axes}


_SCRIPT = r"""
const data = JSON.parse(document.getElementById('atlas-data').textContent);
const NS = 'http://www.w3.org/2000/svg';
function el(tag, attrs, text) {
  const e = tag.startsWith('svg:') ? document.createElementNS(NS, tag.slice(4)) : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
function draw(d) {
  const pts = d.links.concat(...d.axes.map(a => [a[0], a[1]]));
  const xs = pts.map(p => p[0]), ys = pts.map(p => p[1]);
  const x0 = Math.min(...xs), y0 = Math.min(...ys);
  const w = Math.max(Math.max(...xs) - x0, 1e-3), h = Math.max(Math.max(...ys) - y0, 1e-3);
  const pad = 0.08 * Math.max(w, h);
  const svg = el('svg:svg', {viewBox: `${x0 - pad} ${y0 - pad} ${w + 2 * pad} ${h + 2 * pad}`,
                             width: 160, height: 160, role: 'img'});
  const sw = 0.012 * Math.max(w, h, 0.2);
  for (const a of d.axes) {
    svg.appendChild(el('svg:line', {x1: a[0][0], y1: a[0][1], x2: a[1][0], y2: a[1][1],
      stroke: a[2] === 'R' ? '#c0392b' : '#2471a3', 'stroke-width': 2 * sw, 'stroke-dasharray': a[2] === 'P' ? `${3 * sw}` : ''}));
  }
  svg.appendChild(el('svg:polyline', {points: d.links.map(p => p.join(',')).join(' '), fill: 'none',
    stroke: '#333', 'stroke-width': 3 * sw, 'stroke-linejoin': 'round'}));
  return svg;
}
function fmt(v) { return v === null || v === undefined ? '–' : (typeof v === 'number' ? Number(v.toPrecision(4)) : v); }
function render() {
  const goal = document.getElementById('goal').value, freedom = document.getElementById('freedom').value;
  const verdict = document.getElementById('verdict').value;
  const list = document.getElementById('list');
  list.replaceChildren();
  let shown = 0;
  for (const r of data.results) {
    if ((goal && r.goal !== goal) || (freedom && r.freedom !== freedom)) continue;
    if ((verdict === 'feasible' && !r.feasible) || (verdict === 'infeasible' && r.feasible)) continue;
    shown++;
    const a = data.architectures[r.code];
    const card = el('section', {class: 'card ' + (r.feasible ? 'ok' : 'no'), 'data-code': r.code});
    card.appendChild(el('h2', {}, `${r.code} — ${r.goal} by ${r.freedom}: ${r.feasible ? 'feasible' : 'infeasible'}`));
    const row = el('div', {class: 'row'});
    row.appendChild(draw(a.drawing));
    const dh = el('table', {class: 'dh'});
    dh.appendChild(el('tr')).append(...['joint', 'type', 'a (m)', 'α (°)', 'b (m)'].map(t => el('th', {}, t)));
    for (const j of a.dh) dh.appendChild(el('tr')).append(...[j.joint, j.type, fmt(j.a), j.alpha_deg, fmt(j.b)].map(t => el('td', {}, String(t))));
    row.appendChild(dh);
    const info = el('div', {class: 'info'});
    if (r.feasible) {
      info.appendChild(el('p', {}, `added mass ${fmt(r.added_mass)} kg; peak torques ${(r.peak_torque || []).map(fmt).join(', ')}; reflected inertia max/min ${fmt(r.inertia_ratio)}`));
      const des = el('table', {class: 'design'});
      des.appendChild(el('tr')).append(...['link', 'mass (kg)', 'com (m)', 'inertia (kg m²)'].map(t => el('th', {}, t)));
      for (const d of r.design || []) des.appendChild(el('tr')).append(...[d.link, fmt(d.mass), d.com.map(fmt).join(', '), d.inertia.map(fmt).join(', ')].map(t => el('td', {}, String(t))));
      info.appendChild(des);
    } else {
      info.appendChild(el('p', {}, r.reason));
      info.appendChild(el('p', {class: 'cert'}, 'certificate: ' + r.certificate));
    }
    row.appendChild(info);
    card.appendChild(row);
    list.appendChild(card);
  }
  document.getElementById('count').textContent = `${shown} shown`;
}
for (const id of ['goal', 'freedom', 'verdict']) document.getElementById(id).addEventListener('change', render);
render();
"""

_STYLE = """
body { font: 14px system-ui, sans-serif; margin: 1.5em; color: #222; }
.card { border: 1px solid #ccc; border-left: 6px solid #999; margin: .6em 0; padding: .4em .8em; }
.card.ok { border-left-color: #27ae60; } .card.no { border-left-color: #c0392b; }
.card h2 { font-size: 15px; margin: .2em 0; } .row { display: flex; gap: 1.2em; align-items: flex-start; }
table { border-collapse: collapse; } td, th { border: 1px solid #ddd; padding: 1px 6px; font-size: 12px; }
.cert { color: #555; font-size: 12px; } .info { max-width: 48em; }
"""


def atlas_page(db: str) -> str:
    """The page of the atlas database ``db`` (a string of HTML)."""
    from .store import Store

    with Store(db, read_only=True) as store:
        cur = store.con.execute(
            "SELECT code, goal, freedom, feasible, certificate, reason, added_mass, inertia_ratio, peak_torque, "
            "peak_torque_sum, design FROM results ORDER BY feasible DESC, added_mass, peak_torque_sum, code, goal, "
            "freedom"
        )
        names = [d[0] for d in cur.description]
        results = [dict(zip(names, r, strict=True)) for r in cur.fetchall()]
        archs = store.con.execute("SELECT code, dh FROM architectures").fetchall()
        settings = Settings(**{k: tuple(v) if isinstance(v, list) else v for k, v in (store.settings() or {}).items()})
        counts = store.con.execute(
            "SELECT goal, freedom, count(*) FILTER (WHERE feasible), count(*) FROM results GROUP BY ALL ORDER BY ALL"
        ).fetchall()
    for r in results:
        r["peak_torque"] = json.loads(r["peak_torque"])
        r["design"] = json.loads(r["design"])
    architectures = {
        code: {"dh": json.loads(dh), "drawing": drawing(Architecture.parse(code), settings)} for code, dh in archs
    }
    payload = json.dumps({"results": results, "architectures": architectures}).replace("<", "\\u003c")
    goals = sorted({r["goal"] for r in results})
    freedoms = sorted({r["freedom"] for r in results})

    def options(values) -> str:
        return '<option value="">all</option>' + "".join(
            f'<option value="{html.escape(v)}">{html.escape(v)}</option>' for v in values
        )

    summary = "".join(
        f"<tr><td>{html.escape(g)}</td><td>{html.escape(f)}</td><td>{k}</td><td>{n}</td></tr>" for g, f, k, n in counts
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>dynsimp atlas: {html.escape(str(db))}</title>
<style>{_STYLE}</style></head><body>
<h1>Design atlas</h1>
<p>{len(architectures)} architectures; red strokes are revolute axes, dashed blue prismatic ones (arm at q = 0).</p>
<table class="summary"><tr><th>goal</th><th>freedom</th><th>feasible</th><th>of</th></tr>{summary}</table>
<p>goal <select id="goal">{options(goals)}</select> freedom <select id="freedom">{options(freedoms)}</select>
verdict <select id="verdict"><option value="">all</option><option value="feasible">feasible</option>
<option value="infeasible">infeasible</option></select> <span id="count"></span></p>
<div id="list"></div>
<script type="application/json" id="atlas-data">{payload}</script>
<script>{_SCRIPT}</script>
</body></html>
"""
