"""Renders an aimppi episode (.npz) to a PNG: lanes, barriers, every
vehicle's box at a few instants, the ego's trajectory coloured by time.

    PYTHONPATH=python /usr/bin/python3 -m aimppi.tools.render_episode EPISODE.npz OUT.png
"""

import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from aimppi.tools.episode import load_episode

MODE_COLOURS = ["#7f7f7f", "#2ca02c", "#1f77b4", "#d62728", "#ff7f0e"]
MODE_NAMES = ["free", "yield", "follow ego", "block", "ignore"]


def box_corners(x, y, h, length, width):
    c, s = math.cos(h), math.sin(h)
    hl, hw = 0.5 * length, 0.5 * width
    return np.array([[x + c * hl - s * hw, y + s * hl + c * hw],
                     [x - c * hl - s * hw, y - s * hl + c * hw],
                     [x - c * hl + s * hw, y - s * hl - c * hw],
                     [x + c * hl + s * hw, y + s * hl - c * hw]])


def interaction_extent(ep, margin=8.0):
    """Bounds of the ego's path and of whatever came within 40 m of it."""
    pts = [ep.ego_box[:, :2]]
    if ep.num_agents > 0:
        near = np.linalg.norm(ep.agents[:, :, :2] - ep.ego_box[:, None, :2], axis=2) < 40
        pts.append(ep.agents[:, :, :2][near])
    allp = np.vstack(pts)
    return allp.min(axis=0) - margin, allp.max(axis=0) + margin


def render(ep, out_path, snapshots=5):
    lo, hi = interaction_extent(ep)
    span = hi - lo
    # Size the figure to the scene's aspect ratio (plus room for the colour bar).
    ratio = float(span[0] / max(span[1], 1e-6))
    height = float(np.clip(10.0 / max(ratio, 1e-6), 4.0, 9.0))
    width = float(np.clip(height * ratio + 1.5, 6.0, 14.0))
    fig, ax = plt.subplots(figsize=(width, height), dpi=110)
    draw_episode(ax, ep, snapshots)
    m = ep.meta
    met = m.get("metrics", {})
    coop = ", ".join("%.2f" % c for c in ep.agent_coop)
    title = "%s, policy %s, seed %s: %s" % (m["scenario"], m["policy"], m["seed"],
                                            m["termination"])
    if met:
        title += " | v=%.2f m/s, task %s" % (met.get("mean_velocity", float("nan")),
                                            "done" if met.get("task_done") else "not done")
    ax.set_title(title + "\ncooperativeness " + coop, fontsize=9)
    fig.tight_layout()
    fig.savefig(out_path)
    plt.close(fig)


def draw_episode(ax, ep, snapshots=5, legend=True, colorbar=True):
    """Lanes, barriers, boxes at `snapshots` instants, the ego's path by time."""
    lo, hi = interaction_extent(ep)
    for _, _, width, pts in ep.lanes():
        ax.plot(pts[:, 0], pts[:, 1], color="#bbbbbb", lw=0.8, ls="--", zorder=1)
        if len(pts) >= 2:
            d = np.diff(pts, axis=0)
            n = np.stack([-d[:, 1], d[:, 0]], axis=1)
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
            n = np.vstack([n, n[-1:]])
            for side in (-1, 1):
                e = pts + side * 0.5 * width * n
                ax.plot(e[:, 0], e[:, 1], color="#444444", lw=0.6, zorder=1)
    for b in ep.barriers:
        ax.add_patch(Polygon(box_corners(*b), closed=True, fc="#333333", ec="k", zorder=2))

    K = ep.num_steps
    ego_len, ego_w = ep.ego_size()
    idx = sorted(set(np.linspace(0, K - 1, snapshots).astype(int).tolist()))
    for j, k in enumerate(idx):
        alpha = 0.25 + 0.75 * (j + 1) / len(idx)
        for i in range(ep.num_agents):
            x, y, h, _ = ep.agents[k, i]
            ln, wd = ep.agent_param("length")[i], ep.agent_param("width")[i]
            mode = int(ep.agent_mode[k, i])
            ax.add_patch(Polygon(box_corners(x, y, h, ln, wd), closed=True, alpha=alpha,
                                 fc=MODE_COLOURS[mode % 5], ec="k", lw=0.5, zorder=3))
            if k == idx[-1]:
                ax.text(x, y, str(int(ep.agent_ids[i])), fontsize=7, ha="center", va="center",
                        zorder=5)
        bx, by, bh = ep.ego_box[k]
        ax.add_patch(Polygon(box_corners(bx, by, bh, ego_len, ego_w), closed=True, alpha=alpha,
                             fc="#9467bd", ec="k", lw=0.8, zorder=4))
    # Agents' paths over the episode, thin.
    for i in range(ep.num_agents):
        ax.plot(ep.agents[:, i, 0], ep.agents[:, i, 1], color="#999999", lw=0.5, zorder=2)
    sc = ax.scatter(ep.ego_box[:, 0], ep.ego_box[:, 1], c=ep.time, cmap="viridis", s=6, zorder=6)
    if colorbar:
        ax.figure.colorbar(sc, ax=ax, label="time [s]", fraction=0.03)
    if hasattr(ep, "plans") and ep.plans.shape[0] > 0:
        k = idx[len(idx) // 2]
        ax.plot(ep.plans[k, :, 0], ep.plans[k, :, 1], color="#e377c2", lw=1.2, zorder=6,
                label="plan at t=%.1f s" % ep.time[k])

    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    if legend:
        handles = [Polygon(np.zeros((3, 2)), fc=c, ec="k", label=n)
                   for c, n in zip(MODE_COLOURS, MODE_NAMES)]
        handles.append(Polygon(np.zeros((3, 2)), fc="#9467bd", ec="k", label="ego"))
        ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def main(argv=None):
    argv = sys.argv if argv is None else argv
    if len(argv) != 3:
        sys.stderr.write("usage: python3 -m aimppi.tools.render_episode EPISODE.npz OUT.png\n")
        return 2
    try:
        ep = load_episode(argv[1])
    except (OSError, ValueError, KeyError) as e:
        sys.stderr.write("render_episode: %s: %s\n" % (argv[1], e))
        return 1
    render(ep, argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
