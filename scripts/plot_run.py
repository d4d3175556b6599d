#!/usr/bin/python3
"""Figures of one mppi_run trial (Debian's python3-matplotlib and numpy only).

    /usr/bin/python3 scripts/plot_run.py DIR [--layer-z 1.5] [--snapshots 6] [--strict]

Reads from DIR (each file optional; a figure whose inputs are missing is
skipped with a message):
  trajectory.csv        one row per control step (the simulator transport):
                        t, true_<state>, est_<state>, cmd_<control>, w1..w4,
                        wind_fx..fz, cost, iteration_ms, goal_index, failsafe
  summary.json          metrics and the configuration used (mission goals)
  world_primitives.txt  exact obstacles: "cylinder x0 y0 z0 x1 y1 z1 r" (axis end
                        points), "ground z"; also "cylinder_z cx cy r z0 z1",
                        "cylinder_x cy cz r x0 x1", "cylinder_y cx cz r y0 y1"
  maps/world.grid       ground-truth grid (MPPIGRID 1 text format)
  maps/map_NNNN.grid    the controller's map every run.map_snapshot_period seconds
  maps/map_final.grid   the controller's map at the end
A folder of trials (mppi_run --trials: DIR/trial_NNN/) gets the figures of every trial.
Writes DIR/trajectory_3d.png, DIR/top_view.png, DIR/map_layer.png, DIR/states.png.
A ground run (ground_sim's trajectory.csv: columns x, y, theta, speed, clearance;
world_primitives.txt with circle/box/polygon lines; rollouts.csv) gets instead
DIR/top_view.png (world, path, estimate, footprint trail, a snapshot of the
rollouts) and DIR/states.png (speed, commands, clearance).
Exit status: 0, or 1 with --strict when a figure was skipped or failed, 2 on bad usage.
"""
import argparse
import glob
import json
import math
import os
import re
import sys
import traceback

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402


def note(msg):
    print("plot_run: " + msg, file=sys.stderr)


# ---- inputs -------------------------------------------------------------------


def load_trajectory(path):
    """Columns by name; rows with a wrong field count (a cut last line) are dropped."""
    if not os.path.exists(path):
        return None
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = []
        for line in f:
            parts = line.strip().split(",")
            if len(parts) != len(header):
                continue
            try:
                rows.append([float(v) for v in parts])
            except ValueError:
                continue
    if not rows:
        note(f"{path}: no data rows")
        return None
    data = np.array(rows)
    return {name: data[:, i] for i, name in enumerate(header)}


def load_summary(path):
    if not os.path.exists(path):
        return {}
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        note(f"{path}: unreadable ({e}); metrics and goals not shown")
        return {}


def mission_of(summary):
    """(start, goals) from summary.json's configuration, if it holds them."""
    for root in (summary.get("config", {}), summary):
        m = root.get("mission") if isinstance(root, dict) else None
        if isinstance(m, dict) and "goals" in m:
            goals = [list(map(float, g)) for g in m.get("goals", [])]
            start = m.get("start_position", m.get("start"))
            return (list(map(float, start)) if start else None), goals
    return None, []


def load_primitives(path):
    """List of (a, b, r) cylinders (axis end points) and the ground height."""
    if not os.path.exists(path):
        return None, None
    cyl, ground = [], None
    with open(path) as f:
        for n, line in enumerate(f, 1):
            t = line.split()
            if not t or t[0].startswith("#"):
                continue
            try:
                v = [float(x) for x in t[1:]]
                if t[0] == "cylinder" and len(v) == 7:
                    cyl.append((np.array(v[0:3]), np.array(v[3:6]), v[6]))
                elif t[0] == "cylinder_z" and len(v) == 5:
                    cx, cy, r, z0, z1 = v
                    cyl.append((np.array([cx, cy, z0]), np.array([cx, cy, z1]), r))
                elif t[0] == "cylinder_x" and len(v) == 5:
                    cy, cz, r, x0, x1 = v
                    cyl.append((np.array([x0, cy, cz]), np.array([x1, cy, cz]), r))
                elif t[0] == "cylinder_y" and len(v) == 5:
                    cx, cz, r, y0, y1 = v
                    cyl.append((np.array([cx, y0, cz]), np.array([cx, y1, cz]), r))
                elif t[0] == "ground" and len(v) == 1:
                    ground = v[0]
                elif t[0] in ("circle", "box", "polygon", "bounds"):
                    pass  # a ground world's shapes (load_ground_primitives)
                else:
                    note(f"{path}:{n}: unknown primitive '{line.strip()}' ignored")
            except ValueError:
                note(f"{path}:{n}: bad number in '{line.strip()}' ignored")
    return cyl, ground


class Grid:
    """An MPPIGRID 1 file: cells[iz, iy, ix] in {-1, 0, 1}."""

    def __init__(self, path):
        with open(path) as f:
            head = f.readline().split()
            if len(head) != 11 or head[0] != "MPPIGRID" or head[1] != "1":
                raise ValueError(f"{path}:1: not an MPPIGRID 1 header")
            nx, ny, nz = (int(v) for v in head[2:5])
            self.res = [float(v) for v in head[5:8]]
            self.origin = [float(v) for v in head[8:11]]
            lut = np.full(256, 0, dtype=np.int8)
            lut[ord("#")] = 1
            lut[ord("?")] = -1
            cells = np.zeros((nz, ny, nx), dtype=np.int8)
            for iz in range(nz):
                line = f.readline()
                while line.strip() == "":
                    line = f.readline()
                    if not line:
                        raise ValueError(f"{path}: missing layer {iz}")
                if line.split()[0] != "layer":
                    raise ValueError(f"{path}: expected 'layer {iz}'")
                for iy in range(ny):
                    row = f.readline().rstrip("\r\n")
                    if len(row) != nx:
                        raise ValueError(f"{path}: layer {iz} row {iy} has {len(row)} cells, expected {nx}")
                    cells[iz, iy, :] = lut[np.frombuffer(row.encode(), dtype=np.uint8)]
        self.cells = cells
        self.nx, self.ny, self.nz = nx, ny, nz

    def extent_xy(self):
        ox, oy = self.origin[0], self.origin[1]
        return [ox, ox + self.nx * self.res[0], oy, oy + self.ny * self.res[1]]

    def layer_index(self, z):
        iz = int(math.floor((z - self.origin[2]) / self.res[2]))
        return min(max(iz, 0), self.nz - 1)

    def layer_z(self, iz):
        return self.origin[2] + (iz + 0.5) * self.res[2]

    def top_rgb(self):
        """Top view as RGB: darker the larger the occupied share of the column
        (a vertical pole is black, a horizontal bar light grey), tinted blue
        where the column is unknown."""
        occ = (self.cells == 1).mean(axis=0)
        unk = (self.cells == -1).mean(axis=0)
        grey = 1.0 - 0.9 * np.sqrt(occ)
        rgb = np.repeat(grey[:, :, None], 3, axis=2)
        tint = np.array([0.72, 0.76, 0.86])
        rgb = rgb * (1.0 - unk[:, :, None]) + tint[None, None, :] * unk[:, :, None]
        return np.clip(rgb, 0.0, 1.0)


def load_grid(path):
    if not os.path.exists(path):
        return None
    try:
        return Grid(path)
    except (OSError, ValueError) as e:
        note(f"skipping {path}: {e}")
        return None


CELL_CMAP = ListedColormap(["#bdbdbd", "#ffffff", "#202020"])  # unknown, free, occupied


def show_cells(ax, grid, cells2d, title):
    ax.imshow(cells2d + 1, cmap=CELL_CMAP, vmin=0, vmax=2, origin="lower", extent=grid.extent_xy(),
              interpolation="nearest")
    ax.set_title(title)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")


# ---- figure helpers -----------------------------------------------------------


def draw_cylinder_3d(ax, a, b, r, color="#8c6d46"):
    axis = b - a
    length = np.linalg.norm(axis)
    if length <= 0:
        return
    d = axis / length
    tmp = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
    n1 = np.cross(d, tmp)
    n1 /= np.linalg.norm(n1)
    n2 = np.cross(d, n1)
    th = np.linspace(0, 2 * np.pi, 12)
    s = np.array([0.0, length])
    T, S = np.meshgrid(th, s)
    pts = [a[i] + d[i] * S + r * (n1[i] * np.cos(T) + n2[i] * np.sin(T)) for i in range(3)]
    ax.plot_surface(pts[0], pts[1], pts[2], color=color, alpha=0.35, linewidth=0, shade=False)


def draw_goals(ax, start, goals, three_d=False):
    for i, g in enumerate(goals):
        if three_d:
            ax.scatter([g[0]], [g[1]], [g[2]], marker="*", s=160, color="red", depthshade=False)
            ax.text(g[0], g[1], g[2] + 0.3, f"G{i + 1}", color="red")
        else:
            ax.plot(g[0], g[1], "r*", ms=12)
            ax.annotate(f"G{i + 1}", (g[0], g[1]), textcoords="offset points", xytext=(5, 5), color="red")
    if start is not None:
        if three_d:
            ax.scatter([start[0]], [start[1]], [start[2]], marker="o", s=60, color="green", depthshade=False)
        else:
            ax.plot(start[0], start[1], "go", ms=7)


def state_cols(traj, prefix):
    names = [k for k in traj if k.startswith(prefix)]
    return names


def metrics_text(summary):
    m = summary.get("metrics", summary)
    keys = [("n_collisions", "collisions", "{:.0f}"), ("completion_percent", "completion", "{:.1f} %"),
            ("time_s", "time", "{:.1f} s"), ("distance_m", "distance", "{:.1f} m"),
            ("mean_speed_mps", "speed", "{:.2f} m/s"), ("energy_wh", "energy", "{:.2f} Wh"),
            ("mppi_ms_mean", "MPPI", "{:.2f} ms")]
    parts = []
    for k, label, fmt in keys:
        v = m.get(k) if isinstance(m, dict) else None
        if isinstance(v, (int, float)):
            parts.append(f"{label} {fmt.format(v)}")
    return ", ".join(parts)


# ---- figures ------------------------------------------------------------------


def fig_trajectory_3d(d, out):
    traj, prims, world = d["traj"], d["cyl"], d["world"]
    if traj is None:
        return "trajectory.csv missing"
    fig = plt.figure(figsize=(10, 8))
    ax = fig.add_subplot(111, projection="3d")
    if prims:
        for a, b, r in prims:
            draw_cylinder_3d(ax, a, b, r)
    elif world is not None:
        iz, iy, ix = np.nonzero(world.cells == 1)
        if len(ix) > 20000:
            sel = np.linspace(0, len(ix) - 1, 20000).astype(int)
            ix, iy, iz = ix[sel], iy[sel], iz[sel]
        ax.scatter(world.origin[0] + (ix + 0.5) * world.res[0], world.origin[1] + (iy + 0.5) * world.res[1],
                   world.origin[2] + (iz + 0.5) * world.res[2], s=1, color="#8c6d46", alpha=0.2)
    ax.plot(traj["true_x"], traj["true_y"], traj["true_z"], color="tab:blue", lw=2, label="true path")
    if "est_x" in traj:
        ax.plot(traj["est_x"], traj["est_y"], traj["est_z"], color="tab:orange", lw=0.8, ls="--",
                label="estimate")
    draw_goals(ax, d["start"], d["goals"], three_d=True)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    b = d["bounds"]
    ax.set_xlim(b[0], b[1])
    ax.set_ylim(b[2], b[3])
    ax.set_zlim(b[4], b[5])
    ax.set_box_aspect((b[1] - b[0], b[3] - b[2], max(b[5] - b[4], 1e-3) * 2.0))
    ax.set_title("3D trajectory\n" + metrics_text(d["summary"]), fontsize=10)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_top_view(d, out):
    traj, world, final = d["traj"], d["world"], d["final"]
    if traj is None and world is None and final is None:
        return "no trajectory.csv and no maps"
    panels = [(world, "ground truth"), (final, "discovered (final map)")]
    panels = [(g, t) for g, t in panels if g is not None]
    n = max(len(panels), 1)
    fig, axes = plt.subplots(1, n, figsize=(7 * n, 6.5), squeeze=False)
    if not panels:  # no grids: draw the primitives from above
        ax = axes[0][0]
        for a, b, r in d["cyl"] or []:
            if abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-9:
                ax.add_patch(plt.Circle((a[0], a[1]), r, color="#202020"))
            else:
                ax.plot([a[0], b[0]], [a[1], b[1]], color="#7f7f7f", lw=2)
        ax.set_aspect("equal")
        ax.set_title("obstacles (from world_primitives.txt)")
        axs = [ax]
    else:
        axs = []
        for (g, title), ax in zip(panels, axes[0]):
            ax.imshow(g.top_rgb(), origin="lower", extent=g.extent_xy(), interpolation="nearest")
            ax.set_title(f"{title}: top view")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.set_aspect("equal")
            axs.append(ax)
    for ax in axs:
        if traj is not None:
            ax.plot(traj["true_x"], traj["true_y"], color="tab:blue", lw=1.5, label="true path")
        draw_goals(ax, d["start"], d["goals"])
        b = d["bounds"]
        ax.set_xlim(b[0], b[1])
        ax.set_ylim(b[2], b[3])
    axs[0].legend(loc="lower right")
    fig.suptitle(metrics_text(d["summary"]) + "\n(darker: larger share of the column occupied; blue: unknown)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_map_layer(d, out, layer_z, max_snaps):
    snaps = d["snapshots"]
    if not snaps and d["final"] is None:
        return "no map snapshots (maps/map_*.grid)"
    period = d["snapshot_period"]
    chosen = snaps
    if len(snaps) > max_snaps - 1:
        idx = np.unique(np.linspace(0, len(snaps) - 1, max(max_snaps - 1, 1)).round().astype(int))
        chosen = [snaps[i] for i in idx]
    items = [(p, i * period) for p, i in chosen]
    if d["final"] is not None:
        items.append((None, None))
    n = len(items)
    cols = min(n, 4)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.2 * rows), squeeze=False)
    traj = d["traj"]
    iz_used = None
    for k, (path, t) in enumerate(items):
        ax = axes[k // cols][k % cols]
        g = d["final"] if path is None else load_grid(path)
        if g is None:
            ax.set_axis_off()
            continue
        iz = g.layer_index(layer_z)
        iz_used = (iz, g.layer_z(iz))
        label = "final" if t is None else f"t = {t:.0f} s"
        show_cells(ax, g, g.cells[iz], label)
        if traj is not None:
            sel = traj["t"] <= (t if t is not None else np.inf)
            ax.plot(traj["true_x"][sel], traj["true_y"][sel], color="tab:blue", lw=1)
            if np.any(sel):
                ax.plot(traj["true_x"][sel][-1], traj["true_y"][sel][-1], "o", color="tab:blue", ms=5)
        draw_goals(ax, None, d["goals"])
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].set_axis_off()
    if iz_used:
        fig.suptitle(f"controller's map, layer {iz_used[0]} (z = {iz_used[1]:.2f} m) as discovered over time "
                     "(white free, black occupied, grey unknown)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_states(d, out):
    traj = d["traj"]
    if traj is None:
        return "trajectory.csv missing"
    t = traj["t"]
    fig, axes = plt.subplots(5, 1, figsize=(10, 13), sharex=True)
    ax = axes[0]
    for name, c in (("x", "tab:blue"), ("y", "tab:orange"), ("z", "tab:green")):
        if "true_" + name in traj:
            ax.plot(t, traj["true_" + name], color=c, label=name)
        if "est_" + name in traj:
            ax.plot(t, traj["est_" + name], color=c, ls="--", lw=0.7)
    ax.set_ylabel("position [m]")
    ax.legend(loc="upper left", ncol=3)
    ax.set_title("true (solid) and estimated (dashed) state")
    ax = axes[1]
    if all("true_" + n in traj for n in ("vx", "vy", "vz")):
        v = np.sqrt(traj["true_vx"] ** 2 + traj["true_vy"] ** 2 + traj["true_vz"] ** 2)
        ax.plot(t, v, label="|v| true")
    if all("est_" + n in traj for n in ("vx", "vy", "vz")):
        ve = np.sqrt(traj["est_vx"] ** 2 + traj["est_vy"] ** 2 + traj["est_vz"] ** 2)
        ax.plot(t, ve, ls="--", lw=0.7, label="|v| estimate")
    m = d["summary"].get("config", {}).get("mission", {}) if isinstance(d["summary"].get("config"), dict) else {}
    if isinstance(m, dict) and isinstance(m.get("max_speed"), (int, float)):
        ax.axhline(m["max_speed"], color="red", ls=":", label="v_max")
    ax.set_ylabel("speed [m/s]")
    ax.legend(loc="upper left")
    ax = axes[2]
    for name in ("phi", "theta", "psi"):
        if "true_" + name in traj:
            v = traj["true_" + name]
            ax.plot(t, np.degrees(np.unwrap(v) if name == "psi" else v), label=name)
    ax.set_ylabel("attitude [deg]")
    ax.legend(loc="upper left", ncol=3)
    ax = axes[3]
    for i in range(1, 5):
        if f"w{i}" in traj:
            ax.plot(t, traj[f"w{i}"], lw=0.8, label=f"w{i}")
    ax.set_ylabel("rotor speed [rad/s]")
    ax.legend(loc="upper left", ncol=4)
    ax = axes[4]
    for name in ("wind_fx", "wind_fy"):
        if name in traj:
            ax.plot(t, traj[name], lw=0.5, label=name)
    ax.set_ylabel("wind force [N]")
    if "iteration_ms" in traj:
        ax2 = ax.twinx()
        ax2.plot(t, traj["iteration_ms"], color="black", lw=0.6, label="MPPI iteration")
        ax2.set_ylabel("iteration [ms]")
    ax.legend(loc="upper left", ncol=2)
    ax.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


# ---- main ---------------------------------------------------------------------


def bounds_of(d):
    """xmin, xmax, ymin, ymax, zmin, zmax of everything drawn."""
    g = d["world"] or d["final"]
    if g is not None:
        b = [g.origin[0], g.origin[0] + g.nx * g.res[0], g.origin[1], g.origin[1] + g.ny * g.res[1],
             g.origin[2], g.origin[2] + g.nz * g.res[2]]
        return b
    pts = []
    if d["traj"] is not None:
        pts.append(np.stack([d["traj"]["true_x"], d["traj"]["true_y"], d["traj"]["true_z"]], axis=1))
    for a, b, r in d["cyl"] or []:
        pts.append(np.array([a - r, b + r]))
    if d["goals"]:
        pts.append(np.array(d["goals"]))
    if not pts:
        return [0, 1, 0, 1, 0, 1]
    p = np.concatenate(pts)
    lo, hi = p.min(axis=0) - 1.0, p.max(axis=0) + 1.0
    lo[2] = min(lo[2], 0.0)
    return [lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]]


# ---- ground robots (the ground_sim transport) ------------------------------------


def is_ground_run(traj):
    """ground_sim's trajectory.csv: planar pose columns x, y, theta and no true_z."""
    return traj is not None and "theta" in traj and "x" in traj and "true_z" not in traj


def load_ground_primitives(path):
    """World2D primitives: circles, boxes, polygons (and the bounds line, ignored)."""
    shapes = []
    if not os.path.exists(path):
        return shapes
    with open(path) as f:
        for line in f:
            w = line.split()
            try:
                if w and w[0] == "circle" and len(w) >= 4:
                    shapes.append(("circle", [float(v) for v in w[1:4]]))
                elif w and w[0] == "box" and len(w) >= 6:
                    cx, cy, sx, sy, yaw = (float(v) for v in w[1:6])
                    c, sn = math.cos(yaw), math.sin(yaw)
                    pts = [(cx + c * a - sn * b, cy + sn * a + c * b)
                           for a, b in ((-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2))]
                    shapes.append(("polygon", pts))
                elif w and w[0] == "polygon" and len(w) >= 2:
                    n = int(w[1])
                    v = [float(x) for x in w[2:2 + 2 * n]]
                    shapes.append(("polygon", list(zip(v[0::2], v[1::2]))))
            except ValueError:
                continue
    return shapes


def ground_footprint(summary):
    """(radius, polygon or None) from the ground_sim parameters in summary.json."""
    cfg = summary.get("config", {}) if isinstance(summary.get("config"), dict) else {}
    params = (cfg.get("transport") or {}).get("params") or {}
    fp = params.get("footprint") or []
    poly = list(zip(fp[0::2], fp[1::2])) if isinstance(fp, list) and len(fp) >= 6 else None
    r = params.get("radius", 0.3)
    return (float(r) if isinstance(r, (int, float)) else 0.3), poly


def load_rollouts(path):
    """{t: [(xs, ys), ...]} from rollouts.csv."""
    if not os.path.exists(path):
        return {}
    snaps = {}
    with open(path) as f:
        f.readline()
        for line in f:
            p = line.strip().split(",")
            if len(p) != 5:
                continue
            try:
                t, k, x, y = float(p[0]), int(p[1]), float(p[3]), float(p[4])
            except ValueError:
                continue
            rs = snaps.setdefault(t, {})
            rs.setdefault(k, ([], []))
            rs[k][0].append(x)
            rs[k][1].append(y)
    return {t: list(v.values()) for t, v in snaps.items()}


def draw_ground_run(ax, d, background, rollouts=True, shapes=True):
    """A ground run on one axis: the grid `background`, the exact obstacles,
    the footprint trail, a rollout snapshot, the true and estimated paths."""
    traj = d["traj"]
    if background is not None:
        ax.imshow(background.top_rgb(), origin="lower", extent=background.extent_xy(), interpolation="nearest",
                  alpha=0.5 if shapes else 1.0)
    for kind, v in (d["shapes"] if shapes else []):
        if kind == "circle":
            ax.add_patch(plt.Circle((v[0], v[1]), v[2], color="#5b4636"))
        else:
            ax.add_patch(plt.Polygon(v, closed=True, color="#5b4636"))
    x, y, th = traj["x"], traj["y"], traj["theta"]
    # the footprint every ~0.5 m of path
    r, poly = ground_footprint(d["summary"])
    last = None
    for i in range(len(x)):
        if last is not None and math.hypot(x[i] - x[last], y[i] - y[last]) < 0.5 and i != len(x) - 1:
            continue
        last = i
        if poly:
            c, sn = math.cos(th[i]), math.sin(th[i])
            pts = [(x[i] + c * a - sn * b, y[i] + sn * a + c * b) for a, b in poly]
            ax.add_patch(plt.Polygon(pts, closed=True, fill=False, ec="tab:orange", lw=0.6))
        else:
            ax.add_patch(plt.Circle((x[i], y[i]), r, fill=False, ec="tab:orange", lw=0.6))
    snaps = d["rollouts"]
    if rollouts and snaps:
        times = sorted(snaps)
        t0 = times[len(times) // 3]
        for k, (rx, ry) in enumerate(snaps[t0]):
            ax.plot(rx, ry, color="tab:green", lw=0.5, alpha=0.6, label=f"rollouts at t = {t0:.1f} s" if k == 0 else None)
    ax.plot(x, y, color="tab:blue", lw=1.5, label="true path")
    if "est_x" in traj:
        ax.plot(traj["est_x"], traj["est_y"], color="tab:purple", lw=0.8, ls="--", label="estimate")
    ax.plot([], [], color="tab:orange", lw=0.6, label="footprint")
    draw_goals(ax, d["start"], d["goals"])
    b = d["bounds"]
    ax.set_xlim(b[0], b[1])
    ax.set_ylim(b[2], b[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def fig_ground_top_view(d, out):
    world, final = d["world"], d["final"]
    # The discovered map gets its own panel when it is not the world (a lidar map).
    partial = final is not None and (world is None or final.cells.shape != world.cells.shape or
                                     bool((final.cells != world.cells).any()))
    n = 2 if partial else 1
    fig, axes = plt.subplots(1, n, figsize=(11 * n, 7), squeeze=False)
    draw_ground_run(axes[0][0], d, world)
    axes[0][0].legend(loc="lower right", fontsize=8)
    if partial:
        axes[0][0].set_title("ground truth", fontsize=10)
        draw_ground_run(axes[0][1], d, final, rollouts=False, shapes=False)
        axes[0][1].set_title("discovered map at the end (blue: unknown)", fontsize=10)
    s = d["summary"]
    extra = ""
    if isinstance(s.get("min_clearance_m"), (int, float)):
        extra = f", min clearance {s['min_clearance_m']:.2f} m, jerk RMS {s.get('jerk_rms_mps3', 0):.2f} m/s^3"
    fig.suptitle(metrics_text(s) + extra, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_ground_states(d, out):
    traj = d["traj"]
    t = traj["t"]
    cmds = [k for k in traj if k.startswith("cmd_")]
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    axes[0].plot(t, traj["speed"], label="speed (true)")
    axes[0].plot(t, traj["vx"], lw=0.8, label="vx (true)")
    axes[0].set_ylabel("[m/s]")
    axes[0].legend(fontsize=8)
    for k in cmds:
        axes[1].plot(t, traj[k], lw=0.8, label=k)
    axes[1].plot(t, traj["wz"], lw=0.8, ls="--", label="wz (true)")
    axes[1].set_ylabel("command")
    axes[1].legend(fontsize=8)
    clr = np.where(traj["clearance"] < 0, np.nan, traj["clearance"])
    axes[2].plot(t, clr, color="tab:red", label="footprint clearance")
    axes[2].set_ylabel("[m]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description="Figures of one mppi_run trial.")
    ap.add_argument("dir", help="the run's output folder")
    ap.add_argument("--layer-z", type=float, default=1.5, help="height of the map layer figure [m] (default 1.5)")
    ap.add_argument("--snapshots", type=int, default=6, help="map snapshots shown in map_layer.png (default 6)")
    ap.add_argument("--strict", action="store_true", help="exit 1 when a figure was skipped or failed")
    a = ap.parse_args(argv)
    if not os.path.isdir(a.dir):
        note(f"{a.dir}: not a folder; give the --output folder of mppi_run")
        return 2
    D = a.dir
    trials = sorted(glob.glob(os.path.join(D, "trial_[0-9]*")))
    if not os.path.exists(os.path.join(D, "trajectory.csv")) and trials:
        # a multi-trial folder (mppi_run --trials N): the figures of every trial
        rc = 0
        for tdir in trials:
            if os.path.isdir(tdir):
                rc = max(rc, main([tdir if x == a.dir else x for x in argv]))
        return rc
    d = {"traj": load_trajectory(os.path.join(D, "trajectory.csv")),
         "summary": load_summary(os.path.join(D, "summary.json"))}
    d["start"], d["goals"] = mission_of(d["summary"])
    d["cyl"], d["ground"] = load_primitives(os.path.join(D, "world_primitives.txt"))
    d["world"] = load_grid(os.path.join(D, "maps", "world.grid"))
    d["final"] = load_grid(os.path.join(D, "maps", "map_final.grid"))
    snaps = []
    for p in glob.glob(os.path.join(D, "maps", "map_*.grid")):
        m = re.match(r"map_(\d+)\.grid$", os.path.basename(p))
        if m:
            snaps.append((p, int(m.group(1))))
    d["snapshots"] = sorted(snaps, key=lambda s: s[1])
    period = 5.0
    run = d["summary"].get("config", {}).get("run", {}) if isinstance(d["summary"].get("config"), dict) else {}
    if isinstance(run, dict) and isinstance(run.get("map_snapshot_period"), (int, float)):
        period = float(run["map_snapshot_period"])
    d["snapshot_period"] = period
    ground = is_ground_run(d["traj"])
    if d["start"] is None and d["traj"] is not None:
        z0 = 0.0 if ground else d["traj"]["true_z"][0]
        d["start"] = [d["traj"]["true_x"][0], d["traj"]["true_y"][0], z0]
    d["bounds"] = bounds_of(d)

    figures = [("trajectory_3d.png", lambda o: fig_trajectory_3d(d, o)),
               ("top_view.png", lambda o: fig_top_view(d, o)),
               ("map_layer.png", lambda o: fig_map_layer(d, o, a.layer_z, max(a.snapshots, 2))),
               ("states.png", lambda o: fig_states(d, o))]
    if ground:
        d["shapes"] = load_ground_primitives(os.path.join(D, "world_primitives.txt"))
        d["rollouts"] = load_rollouts(os.path.join(D, "rollouts.csv"))
        figures = [("top_view.png", lambda o: fig_ground_top_view(d, o)),
                   ("states.png", lambda o: fig_ground_states(d, o))]
    bad = 0
    for name, fn in figures:
        out = os.path.join(D, name)
        try:
            why = fn(out)
        except Exception as e:  # one broken figure must not stop the others
            traceback.print_exc()
            why = f"failed: {e}"
            plt.close("all")
        if why:
            note(f"skipping {name}: {why}")
            bad += 1
        else:
            print(out)
    return 1 if (bad and a.strict) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
