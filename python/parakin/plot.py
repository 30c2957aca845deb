# SPDX-License-Identifier: BSD-3-Clause
"""Pictures of parallel manipulators with matplotlib (3-D axes).

draw_manipulator: one configuration (base, branches with their joints, platform), three
branches or the 3-4 form. draw_modes: every assembly mode of an FDP answer side by side,
the sensed joints filled and the unsensed ones hollow. conditioning_slice: the conditioning
index over a horizontal slice of the workspace at a fixed orientation, with hcd's
near-uncertainty threshold as a contour. Lengths in the model's unit.
"""

import math

import numpy as np

import parakin

# Branch colours, in branch order (matplotlib's default cycle).
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
# Branch i of the 3-4 form is branch SLOT_IN_VIEW[i] of view VIEW_OF_BRANCH[i] (model/four_branch.hpp).
VIEW_OF_BRANCH = (0, 1, 0, 0)
SLOT_IN_VIEW = (0, 0, 1, 2)
# Marker areas of joints 1, 2, 3: a joint at the same place as the one before it is drawn inside it.
JOINT_SIZES = (90, 50, 18)


def _pyplot():
    import matplotlib.pyplot as plt  # imported when first drawing: parakin itself does not need matplotlib
    return plt


def _branches(model):
    """(three-branch model, slot) of each branch: the model itself, or the 3-4 form's views."""
    if isinstance(model, parakin.FourBranchModel):
        views = (model.view(0), model.view(1))
        return [(views[VIEW_OF_BRANCH[i]], SLOT_IN_VIEW[i]) for i in range(4)]
    return [(model, i) for i in range(3)]


def branch_polylines(model, q):
    """The joint positions of each branch at joint values q (B, 3): a list of B (5, 3) arrays,
    base origin, joint frames 1-3 origins and the spherical centre, in F0 (model unit)."""
    q = np.asarray(q, dtype=float)
    lines = []
    for i, (m, slot) in enumerate(_branches(model)):
        frames = parakin.branch_frames(m, slot, q[i])
        end = parakin.branch_end(m, slot, q[i])
        lines.append(np.vstack([frames[:, :3, 3], end]))
    return lines


def draw_manipulator(model, q, ax=None, sensed=None, title=None, platform_points=None):
    """Draws the manipulator at joint values q (B, 3) on a 3-D axes (made if None): the base
    (its branch origins joined), each branch from its base through its joints to the
    spherical centre, and the platform (the branch ends joined). `sensed` (a pattern or a
    (B, 3) bool array) marks joints: filled sensed, hollow unsensed. Returns the axes."""
    plt = _pyplot()
    if ax is None:
        ax = plt.figure(figsize=(5, 5)).add_subplot(projection="3d")
    lines = branch_polylines(model, q)
    count = len(lines)
    mask = _sensed_mask(sensed, count)
    bases = np.array([line[0] for line in lines])
    ends = np.array([line[-1] for line in lines]) if platform_points is None else np.asarray(platform_points)
    if count == 4:  # the platform triangle of the 3-4 form: p_01 p_2 p_3
        ends = ends[[0, 2, 3]]
    closed = np.vstack([bases, bases[:1]])
    ax.plot(closed[:, 0], closed[:, 1], closed[:, 2], color="0.5", lw=1.5, ls="--")
    for i, line in enumerate(lines):
        colour = COLOURS[i % len(COLOURS)]
        ax.plot(line[:, 0], line[:, 1], line[:, 2], color=colour, lw=2)
        for j in range(3):  # joint j's axis is the z axis of frame j; coincident joints nest, largest first
            ax.scatter(*line[j], s=JOINT_SIZES[j], color=colour if mask[i][j] else "white", edgecolors=colour,
                       linewidths=1.5, depthshade=False)
        ax.scatter(*line[-1], s=20, color="k", depthshade=False)
    tri = np.vstack([ends, ends[:1]])
    ax.plot(tri[:, 0], tri[:, 1], tri[:, 2], color="k", lw=2.5)
    ax.plot_trisurf(ends[:, 0], ends[:, 1], ends[:, 2], color="0.6", alpha=0.35)
    _equal_axes(ax, np.vstack(lines))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def draw_modes(model, result, sensed=None, ncols=None, fig=None, size=3.2):
    """Every assembly mode of an FDP answer (fdp() / fdp_four()) side by side, one 3-D axes
    each, titled with its pose; `sensed` (the pattern solved) marks the sensed joints.
    Returns the figure."""
    plt = _pyplot()
    count = len(result)
    if count == 0:
        raise ValueError(f"draw_modes: the answer has no assembly mode (status {result.status!r})")
    ncols = ncols or min(count, 4)
    nrows = math.ceil(count / ncols)
    if fig is None:
        fig = plt.figure(figsize=(size * ncols, size * nrows + 0.4))
    joints, poses, points = result.joints, result.poses, result.points
    for k in range(count):
        ax = fig.add_subplot(nrows, ncols, k + 1, projection="3d")
        rpy = parakin.rpy(poses[k])
        p = poses[k][:3, 3]
        title = (f"mode {k + 1}: rpy {rpy[0]:.2f} {rpy[1]:.2f} {rpy[2]:.2f}\n"
                 f"p {p[0]:.2f} {p[1]:.2f} {p[2]:.2f} {model.unit}")
        if result.approximate[k]:
            title += " (approximate)"
        draw_manipulator(model, joints[k], ax=ax, sensed=sensed, title=title, platform_points=points[k])
    case = getattr(result, "sensing_case", None) or getattr(result, "method", "")
    fig.suptitle(f"{model.name}: {case}, {count} assembly modes (filled: sensed joints; joints 1, 2, 3 "
                 f"large to small)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / (size * nrows + 0.4)))
    return fig


def conditioning_slice(model, actuated="111/111/111", z=None, rpy=(0.0, 0.0, 0.0), extent=None, n=61,
                       threshold=None, ax=None, reference=None):
    """The conditioning index of layout `actuated` over the horizontal slice z = const of the
    workspace, at platform orientation rpy (phi_z, theta_y, psi_x), on an n x n grid of x, y
    within `extent` (xmin, xmax, ymin, ymax; default +-length_scale/2 about the reference).
    Each pose's joints are the inverse-displacement solution of each branch nearest those of
    `reference` (a 4x4 pose, default the slice's centre): one working mode throughout. The
    near-uncertainty threshold (default hcd's, Settings().near_uncertainty) is drawn as a
    contour. Unreachable poses are blank. Returns (ax, index) with index (n, n), rows along y."""
    plt = _pyplot()
    if z is None:
        z = 0.0
    if threshold is None:
        threshold = parakin.Settings().near_uncertainty
    half = model.length_scale / 2
    centre = reference[:3, 3] if reference is not None else np.array([0.0, 0.0, z])
    if extent is None:
        extent = (centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half)
    if reference is None:
        reference = parakin.pose(rpy, (centre[0], centre[1], z))
    q_ref = np.zeros((3, 3))
    for i, sols in enumerate(parakin.ik(model, reference)):
        if len(sols) == 0:
            raise ValueError("conditioning_slice: the reference pose is out of reach; give another z or reference")
        q_ref[i] = sols[0]
    xs = np.linspace(extent[0], extent[1], n)
    ys = np.linspace(extent[2], extent[3], n)
    q = np.full((n * n, 3, 3), np.nan)
    reachable = np.zeros(n * n, dtype=bool)
    for r, y in enumerate(ys):
        for c, x in enumerate(xs):
            k = r * n + c
            ok = True
            for i, sols in enumerate(parakin.ik(model, parakin.pose(rpy, (x, y, z)))):
                if len(sols) == 0:
                    ok = False
                    break
                q[k, i] = sols[np.argmin(np.linalg.norm(sols - q_ref[i], axis=1))]
            reachable[k] = ok
    index = np.full(n * n, np.nan)
    if reachable.any():
        index[reachable] = parakin.conditioning_index(model, q[reachable], actuated)
    index = index.reshape(n, n)
    if ax is None:
        ax = plt.figure(figsize=(5.5, 4.5)).add_subplot()
    image = ax.imshow(index, origin="lower", extent=extent, cmap="viridis", vmin=0, vmax=max(1e-9, np.nanmax(index)
                                                                                               if reachable.any() else 1))
    ax.figure.colorbar(image, ax=ax, label="conditioning index")
    if reachable.any() and np.nanmin(index) < threshold < np.nanmax(index):
        ax.contour(xs, ys, index, levels=[threshold], colors="red", linewidths=1.5)
    ax.plot([], [], color="red", label=f"near uncertainty ({threshold:g})")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel(f"x ({model.unit})")
    ax.set_ylabel(f"y ({model.unit})")
    ax.set_title(f"{model.name}: layout {actuated if isinstance(actuated, str) else 'custom'}, z = {z:g}, "
                 f"rpy = {tuple(round(float(a), 3) for a in rpy)}", fontsize=9)
    return ax, index


def _sensed_mask(sensed, count):
    if sensed is None:
        return [[True] * 3 for _ in range(count)]
    if isinstance(sensed, str):
        groups = sensed.split("/")
        if len(groups) != count or any(len(g) != 3 or set(g) - {"0", "1"} for g in groups):
            raise ValueError(f"sensed: expected {count} groups of three 0/1 separated by '/', got {sensed!r}")
        return [[c == "1" for c in g] for g in groups]
    mask = np.asarray(sensed, dtype=bool)
    if mask.shape != (count, 3):
        raise ValueError(f"sensed: expected shape ({count}, 3), got {mask.shape}")
    return mask.tolist()


def _equal_axes(ax, points):
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, radius = (lo + hi) / 2, max(hi - lo) / 2 * 1.1
    ax.set_xlim(centre[0] - radius, centre[0] + radius)
    ax.set_ylim(centre[1] - radius, centre[1] + radius)
    ax.set_zlim(centre[2] - radius, centre[2] + radius)
    ax.set_box_aspect((1, 1, 1))
