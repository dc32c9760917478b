"""3D and top-down renderings of a tissue, cells coloured by region or by a field."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from .common import LENGTH, REGION_COLOURS, REGION_NAMES


def axis_labels3d(ax, pad=0.0, fontsize=7):
    """x, y, z labels in cell sides on a 3D axes, with few ticks on the (short) z axis, so
    that labels and tick labels neither overlap nor leave the panel."""
    for lab in "xyz":   # the z label closer to its (short) axis: it belongs to this panel, not the next
        getattr(ax, f"set_{lab}label")(f"{lab} ({LENGTH})", labelpad=pad - 4 if lab == "z" else pad,
                                       fontsize=fontsize)
    ax.tick_params(labelsize=6, pad=-1)
    ax.zaxis.set_major_locator(MaxNLocator(3))
    ax.xaxis.set_major_locator(MaxNLocator(4))
    ax.yaxis.set_major_locator(MaxNLocator(4))


def _limits(ax, X):
    lo, hi = X.min(axis=0), X.max(axis=0)
    mid = (lo + hi) / 2
    half = (hi - lo).max() / 2
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(max(lo[2], mid[2] - half), mid[2] + half)
    ax.set_box_aspect((1, 1, max((hi[2] - lo[2]) / (2 * half), 0.25)))


def tissue3d(ax, X, polys, facecolors, title=None, elev=28, azim=-60, edge="0.25"):
    """Draw polygons in 3D with the given face colours; labelled axes."""
    coll = Poly3DCollection([X[p] for p in polys], facecolors=facecolors, edgecolors=edge, linewidths=0.3)
    ax.add_collection3d(coll)
    _limits(ax, X)
    ax.view_init(elev=elev, azim=azim)
    axis_labels3d(ax)
    if title:
        ax.set_title(title)
    return coll


def region_colours(region):
    return [REGION_COLOURS[int(r)] for r in region]


def field_colours(values, cmap="viridis", vmin=None, vmax=None, centre=None):
    """Face colours and a ScalarMappable for a colour bar."""
    v = np.asarray(values, float)
    if centre is not None:
        m = np.nanmax(np.abs(v - centre)) if np.isfinite(v).any() else 1.0
        vmin, vmax = centre - m, centre + m
    vmin = np.nanmin(v) if vmin is None else vmin
    vmax = np.nanmax(v) if vmax is None else vmax
    if vmax <= vmin:
        vmax = vmin + 1e-12
    norm = plt.Normalize(vmin, vmax)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    cols = sm.to_rgba(np.nan_to_num(v, nan=vmin))
    cols[~np.isfinite(v)] = (0.75, 0.75, 0.75, 1.0)
    return cols, sm


def topdown(ax, X, polys, facecolors, title=None, edge="0.3"):
    """Polygons seen from above (x, y)."""
    coll = PolyCollection([X[p][:, :2] for p in polys], facecolors=facecolors, edgecolors=edge, linewidths=0.4)
    ax.add_collection(coll)
    ax.set_xlim(X[:, 0].min() - 0.5, X[:, 0].max() + 0.5)
    ax.set_ylim(X[:, 1].min() - 0.5, X[:, 1].max() + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({LENGTH})")
    ax.set_ylabel(f"y ({LENGTH})")
    if title:
        ax.set_title(title)
    return coll


def region_legend(ax, loc="upper right"):
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(facecolor=REGION_COLOURS[k], edgecolor="0.3", label=REGION_NAMES[k]) for k in (2, 1, 0)],
              loc=loc, fontsize=6)


def ellipses3d(ax, centres, axes, values, scale=1.0, color="C3", n=40):
    """Shape-matrix ellipses in each cell's plane: semi-axes ``scale*sqrt(value)``."""
    t = np.linspace(0, 2 * np.pi, n)
    segs = []
    for c, a, v in zip(centres, axes, values):
        r1, r2 = scale * np.sqrt(max(v[0], 0)), scale * np.sqrt(max(v[1], 0))
        pts = c + np.outer(np.cos(t), a[0] * r1) + np.outer(np.sin(t), a[1] * r2)
        segs.append(pts)
    ax.add_collection3d(Line3DCollection(segs, colors=color, linewidths=0.6))


def arrows3d(ax, centres, directions, length, color="k"):
    segs = [np.stack([c - 0.5 * length * d, c + 0.5 * length * d]) for c, d in zip(centres, directions)]
    ax.add_collection3d(Line3DCollection(segs, colors=color, linewidths=0.7))
