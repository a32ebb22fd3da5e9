"""Paths considered step by step, drawn by a meshcat page from compact data.

A mover (a rover, say) costs a set of planar paths at every step of a run and follows one.
Drawn as meshcat objects, every step's set is its own geometry (a run of 150 steps costing 30
paths of 21 samples is 6 MB of page), although the sets are the same few paths seen from the
mover's pose. Here each distinct path is stored once in the mover's frame (x ahead, y left),
each step as the indices of its paths, and the page draws them itself: at step t of the
animation, the paths costed at t as thin lines and the one followed as a thick band, both at
the pose before the step, and the trail driven so far as a wider band. The step is read from
an animated node, :data:`CLOCK`, whose x coordinate is the step number (:func:`animate_clock`).

The page's script uses meshcat's ``viewer`` (its scene is z up, as Drake's world) and
``MeshCat.THREE``, as :func:`toolbox.report.meshcat.overlay` does. This file knows no domain.
"""

from __future__ import annotations

import base64
import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolbox.report.meshcat import Canvas, Colour

CLOCK = "clock"
"""The node whose animated x coordinate is the step number."""


@dataclass(frozen=True)
class SteppedPaths:
    """One mover: ``poses`` ``(T, 3)`` (x, y, heading) before each step and at the end,
    ``candidates[t]`` ``(N, S, 2)`` the paths costed at step t (world frame, each starting
    at the pose), ``chosen[t]`` the index of the one followed; drawn ``lift`` m above the
    ground in ``colour``."""

    colour: Colour
    poses: np.ndarray
    candidates: Sequence[np.ndarray]
    chosen: Sequence[int]
    lift: float = 0.1


def animate_clock(canvas: Canvas, n_steps: int, seconds_per_step: float) -> None:
    """Key the clock from step 0 at time 0 to step ``n_steps`` (during a recording)."""
    canvas.place(CLOCK, [0.0, 0.0, 0.0], time_s=0.0)
    canvas.place(CLOCK, [float(n_steps), 0.0, 0.0], time_s=n_steps * seconds_per_step)


def local_paths(movers: Sequence[SteppedPaths], decimals: int = 3) -> tuple[np.ndarray, list[dict]]:
    """The distinct paths ``(U, S, 2)`` of every step of every mover, in the mover's frame at
    that step (equal to ``decimals`` decimals of a metre are one), and per mover the number
    of paths of each step, their indices in all steps, and the index of each step's followed
    path."""
    table: dict[bytes, int] = {}
    rows: list[np.ndarray] = []
    out = []
    for mover in movers:
        counts, picks, followed = [], [], []
        for pose, paths, best in zip(mover.poses, mover.candidates, mover.chosen):
            c, s = np.cos(pose[2]), np.sin(pose[2])
            local = (np.asarray(paths, float) - pose[:2]) @ np.array([[c, -s], [s, c]])
            if rows and local.shape[1:] != rows[0].shape:
                raise ValueError(f"paths of {local.shape[1]} samples among paths of {rows[0].shape[0]}")
            ids = []
            for path in np.round(local, decimals) + 0.0:  # + 0.0: no negative zeros in the keys
                key = path.tobytes()
                if key not in table:
                    table[key] = len(rows)
                    rows.append(path)
                ids.append(table[key])
            counts.append(len(ids))
            picks.extend(ids)
            followed.append(ids[int(best)])
        out.append({"counts": counts, "picks": picks, "followed": followed})
    return (np.asarray(rows) if rows else np.zeros((0, 2, 2))), out


def _b64(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def _hex(colour: Colour) -> int:
    return int("".join(f"{int(255 * c):02x}" for c in colour[:3]), 16)


def stepped_paths_data(movers: Sequence[SteppedPaths], thin_px: float = 1.0, followed_m: float = 0.24,
                       trail_m: float = 0.6) -> dict:
    """What the page's script reads (see the module docstring): the distinct paths as int16
    multiples of ``scale`` m, and per mover its colour, height, poses (float32) and steps
    (int16 indices); the followed path is a band ``followed_m`` wide, the trail ``trail_m``."""
    table, steps = local_paths(movers)
    scale = max(float(np.abs(table).max(initial=0.0)) / 32000.0, 1e-3)
    if len(table) > 32767:
        raise ValueError(f"{len(table)} distinct paths: more than int16 indices hold")
    return {
        "clock": CLOCK, "samples": int(table.shape[1]), "scale": scale, "thin_px": thin_px,
        "followed_m": followed_m, "trail_m": trail_m,
        "paths": _b64(np.round(table / scale).astype("<i2")),
        "movers": [{"colour": _hex(m.colour), "opacity": float(m.colour[3]), "lift": float(m.lift),
                    "poses": _b64(np.asarray(m.poses, "<f4")),
                    "counts": _b64(np.asarray(s["counts"], "<i2")), "picks": _b64(np.asarray(s["picks"], "<i2")),
                    "followed": _b64(np.asarray(s["followed"], "<i2"))}
                   for m, s in zip(movers, steps)]}


STEPPED_JS = """
(function(){
  var D = %s;
  if (typeof viewer === 'undefined' || typeof MeshCat === 'undefined') return;
  var T = MeshCat.THREE, S = D.samples;
  function arr(type, s){ var b = atob(s), u = new Uint8Array(b.length);
    for (var i = 0; i < b.length; i++) u[i] = b.charCodeAt(i); return new type(u.buffer); }
  var table = arr(Int16Array, D.paths);
  function band(xy, n, z, half){  // a flat band along n points xy (2n floats), z up
    var pos = new Float32Array(6 * n), idx = [];
    for (var i = 0; i < n; i++) {
      var a = Math.max(i - 1, 0), b = Math.min(i + 1, n - 1);
      var dx = xy[2 * b] - xy[2 * a], dy = xy[2 * b + 1] - xy[2 * a + 1], l = Math.hypot(dx, dy) || 1;
      var nx = -dy / l * half, ny = dx / l * half;
      pos.set([xy[2 * i] + nx, xy[2 * i + 1] + ny, z, xy[2 * i] - nx, xy[2 * i + 1] - ny, z], 6 * i);
      if (i > 0) idx.push(2 * i - 2, 2 * i - 1, 2 * i, 2 * i - 1, 2 * i + 1, 2 * i);
    }
    var g = new T.BufferGeometry(); g.setAttribute('position', new T.BufferAttribute(pos, 3)); g.setIndex(idx);
    return g;
  }
  function world(j, pose, out, at){  // path j of the table at a pose, as 2S floats from out[at]
    var c = Math.cos(pose[2]), s = Math.sin(pose[2]);
    for (var i = 0; i < S; i++) {
      var x = table[2 * (j * S + i)] * D.scale, y = table[2 * (j * S + i) + 1] * D.scale;
      out[at + 2 * i] = pose[0] + c * x - s * y; out[at + 2 * i + 1] = pose[1] + s * x + c * y;
    }
  }
  var movers = D.movers.map(function(m){
    var poses = arr(Float32Array, m.poses), counts = arr(Int16Array, m.counts), picks = arr(Int16Array, m.picks);
    var followed = arr(Int16Array, m.followed), start = [0], n_max = 0;
    for (var t = 0; t < counts.length; t++) { start.push(start[t] + counts[t]); n_max = Math.max(n_max, counts[t]); }
    var colour = new T.Color().setHex(m.colour), see = m.opacity < 1;
    var thin = new T.LineSegments(new T.BufferGeometry(), new T.LineBasicMaterial(
      {color: colour, linewidth: D.thin_px, transparent: see, opacity: m.opacity}));
    thin.geometry.setAttribute('position', new T.BufferAttribute(new Float32Array(6 * n_max * (S - 1)), 3));
    var thick = new T.Mesh(new T.BufferGeometry(), new T.MeshBasicMaterial(
      {color: colour, side: T.DoubleSide, transparent: see, opacity: m.opacity}));
    var xy = new Float32Array(2 * (poses.length / 3));
    for (var i = 0; i < xy.length / 2; i++) { xy[2 * i] = poses[3 * i]; xy[2 * i + 1] = poses[3 * i + 1]; }
    var trail = new T.Mesh(band(xy, xy.length / 2, m.lift, D.trail_m / 2), thick.material);
    [thin, thick, trail].forEach(function(o){ o.frustumCulled = false; viewer.scene.add(o); });
    return {m: m, poses: poses, counts: counts, picks: picks, followed: followed, start: start,
            thin: thin, thick: thick, trail: trail, step: -1};
  });
  function show(v, t){
    var n_poses = v.poses.length / 3, s = Math.max(0, Math.min(t, n_poses - 1));
    if (s === v.step) return false;
    v.step = s; v.trail.geometry.setDrawRange(0, 6 * s);
    var costing = s < v.counts.length;
    v.thin.visible = v.thick.visible = costing;
    if (!costing) return true;
    var pose = [v.poses[3 * s], v.poses[3 * s + 1], v.poses[3 * s + 2]], line = new Float32Array(2 * S);
    var pos = v.thin.geometry.attributes.position.array, k = 0, z = v.m.lift;
    for (var p = v.start[s]; p < v.start[s + 1]; p++) {
      world(v.picks[p], pose, line, 0);
      for (var i = 0; i + 1 < S; i++) {
        pos.set([line[2 * i], line[2 * i + 1], z, line[2 * i + 2], line[2 * i + 3], z], k); k += 6;
      }
    }
    v.thin.geometry.attributes.position.needsUpdate = true;
    v.thin.geometry.setDrawRange(0, k / 3);
    world(v.followed[s], pose, line, 0);
    v.thick.geometry.dispose(); v.thick.geometry = band(line, S, z + 0.05, D.followed_m / 2);
    return true;
  }
  function tick(){
    var clock = viewer.scene_tree.find(['drake', D.clock]).object.position.x, changed = false;
    movers.forEach(function(v){ changed = show(v, Math.floor(clock + 1e-6)) || changed; });
    if (changed) viewer.set_dirty();
    requestAnimationFrame(tick);
  }
  tick();
})();
"""


def stepped_paths_html(movers: Sequence[SteppedPaths], **widths: float) -> str:
    """The page's script drawing ``movers`` step by step (see the module docstring); put it
    after meshcat's page (:meth:`toolbox.report.meshcat.Canvas.write_html`'s ``extra_html``)."""
    data = json.dumps(stepped_paths_data(movers, **widths), separators=(",", ":"))
    return f"<script id=toolbox-stepped-paths>{STEPPED_JS % data}</script>"
