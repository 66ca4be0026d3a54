"""Every matplotlib figure of mavplan, imported only when a figure is drawn.

Figures are drawn with Matplotlib's object API (a ``Figure`` on the Agg canvas), never through
pyplot: pyplot's import alone cost more than a plan, and it keeps a registry of open figures
that a notebook's own figures share. Small pieces (``draw_scenario``, ``draw_path``) compose
into the figures; ``save_figure`` writes a PNG atomically. Positions are ENU metres.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from mavplan.ioutil import write_atomic

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mavplan.planning.fleet import FleetPlan
    from mavplan.planning.result import Plan
    from mavplan.scenario import Scenario

METHOD_STYLE: dict[str, dict[str, Any]] = {
    "greedy": {"color": "tab:blue", "linestyle": "-", "marker": "o", "label": "proposed (greedy)"},
    "strip": {"color": "tab:orange", "linestyle": "--", "marker": "s", "label": "strip-based"},
    "zigzag": {"color": "tab:green", "linestyle": ":", "marker": "^", "label": "zig-zag line"},
    "search": {"color": "tab:purple", "linestyle": "-.", "marker": "D", "label": "search (ours)"},
}


def new_figure(width_in: float, height_in: float) -> Figure:
    """An empty figure of ``width_in`` × ``height_in`` inches on its own Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def style(method: str) -> dict[str, Any]:
    """Line style of a planning method (a neutral one for methods without their own)."""
    return dict(METHOD_STYLE.get(method, {"color": "tab:purple", "label": method}))


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` as a PNG (``dpi`` dots per inch, cropped to its content) atomically."""

    def save(fh) -> None:
        fig.savefig(fh, format="png", dpi=dpi, bbox_inches="tight")

    return write_atomic(path, save, binary=True)


def draw_scenario(ax, scenario: Scenario, visited: Sequence[str] = ()) -> None:
    """Area, communication disks, sensors (filled when visited), start and end on ``ax``."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    xmin, ymin, xmax, ymax = scenario.area_m
    ax.add_patch(
        Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, ls="--", ec="0.6", lw=0.8)
    )
    c, r = scenario.centers, scenario.radii
    if scenario.n:
        hit = np.isin(scenario.ids, list(visited))
        disks = [Circle(tuple(p), rad) for p, rad in zip(c, r, strict=True)]
        ax.add_collection(
            PatchCollection(disks, facecolor="0.85", edgecolor="0.55", lw=0.5, alpha=0.6)
        )
        free = {"facecolors": "white", "edgecolors": "k", "lw": 0.8}
        ax.scatter(c[~hit, 0], c[~hit, 1], s=14, zorder=3, label="sensor", **free)
        ax.scatter(c[hit, 0], c[hit, 1], s=14, c="k", zorder=3, label="visited sensor")
    s, e = scenario.start, scenario.end
    ax.plot(*s, marker="^", ms=9, color="tab:green", ls="none", zorder=4, label="start q0")
    ax.plot(*e, marker="s", ms=8, color="tab:red", ls="none", zorder=4, label="end qF")
    pad = 0.04 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(min(xmin, s[0], e[0]) - pad, max(xmax, s[0], e[0]) + pad)
    ax.set_ylim(min(ymin, s[1], e[1]) - pad, max(ymax, s[1], e[1]) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    if not scenario.wind.calm:
        draw_wind(ax, scenario.wind.velocity_m_s, f"wind {scenario.wind.describe()}")


def draw_wind(ax, velocity_m_s: ArrayLike, label: str, corner: tuple[float, float] = (0.14, 0.92)):
    """An arrow along the air's motion (east, north) in a corner of ``ax``, labelled."""
    v = np.asarray(velocity_m_s, float)
    u = 0.06 * v / max(float(np.hypot(*v)), 1e-12)
    x, y = corner
    ax.annotate(
        "",
        xy=(x + u[0], y + u[1]),
        xytext=(x - u[0], y - u[1]),
        xycoords="axes fraction",
        arrowprops={"arrowstyle": "-|>", "color": "tab:cyan", "lw": 2},
        zorder=5,
    )
    ax.text(x, y - 0.09, label, transform=ax.transAxes, ha="center", fontsize=7, color="teal")


def draw_path(ax, xy: ArrayLike, method: str = "", waypoints: bool = False, **kw: Any) -> None:
    """A polyline (M, 2) on ``ax`` in the style of ``method``; ``waypoints`` marks vertices."""
    p = np.asarray(xy, float).reshape(-1, 2)
    st = style(method)
    st.pop("marker", None)
    st["linestyle"] = "-"  # dashes hide among the disks; colour tells the methods apart
    st.update(kw)
    if waypoints:
        st["marker"] = "o"
        st.setdefault("ms", 3)
    ax.plot(p[:, 0], p[:, 1], lw=st.pop("lw", 1.4), zorder=2, **st)


def plan_title(plan: Plan) -> str:
    sc = plan.scenario
    turns = f", turn radius {plan.turn_radius_m:.0f} m" if plan.turn_radius_m > 0 else ""
    if not sc.wind.calm:
        turns += f", {plan.duration_s:.0f} s in the wind"
    return (
        f"{plan.method}: K = {plan.k} of {sc.n}, length {plan.length_m:.0f} m, "
        f"T = {sc.uav.flight_time_s:g} s{turns}"
    )


def save_plan_figure(plan: Plan, path: str | Path) -> Path:
    """The plan over its scenario: area, disks, path, visited sensors, start and end."""
    fig = new_figure(6.4, 6.4)
    ax = fig.subplots()
    draw_scenario(ax, plan.scenario, plan.visited)
    label = f"path ({plan.method})"
    if plan.poses is None:
        draw_path(ax, plan.waypoints_m, plan.method, plan.method == "greedy", label=label)
    else:  # the curve drawn smooth, each pose in a disk as an arrow along its heading
        from mavplan.geometry import sample_curve

        draw_path(ax, sample_curve(plan.curve, np.radians(2.0)), plan.method, label=label)
        q = np.array([p for p, s in zip(plan.poses, plan.pose_sensors, strict=True) if s])
        if len(q):
            ax.quiver(
                q[:, 0],
                q[:, 1],
                np.cos(q[:, 2]),
                np.sin(q[:, 2]),
                zorder=4,
                width=0.004,
                scale=40,
                color="tab:blue",
                label="pose (heading)",
            )
    ax.set_title(plan_title(plan), fontsize=10)
    ax.legend(loc="lower right", fontsize=7, framealpha=0.85)
    return save_figure(fig, path)


def _draw_flown(ax, sc: Scenario, report: dict[str, Any]) -> None:
    """The scenario's disks, those the flight entered filled, those it missed outlined in red."""
    from matplotlib.patches import Circle

    draw_scenario(ax, sc, report["flown"])
    for sid in report["missed"]:
        i = sc.ids.index(sid)
        ax.add_patch(Circle(tuple(sc.centers[i]), sc.radii[i], fill=False, ec="tab:red", lw=1.2))


def save_fleet_figure(fleet: FleetPlan, path: str | Path) -> Path:
    """A fleet plan over its scenario: every route in its own colour, with its start and end."""
    fig = new_figure(6.4, 6.4)
    ax = fig.subplots()
    draw_scenario(ax, fleet.scenario, fleet.visited)
    colours = [f"C{i % 10}" for i in range(len(fleet.routes))]
    for vid, route, colour in zip(fleet.ids, fleet.routes, colours, strict=True):
        draw_path(ax, route.timing_points, color=colour, label=f"{vid}: K = {route.k}")
        ax.plot(*route.scenario.start, marker="^", ms=7, color=colour, ls="none", zorder=4)
        ax.plot(*route.scenario.end, marker="s", ms=6, color=colour, ls="none", zorder=4)
    sc = fleet.scenario
    ax.set_title(
        f"{fleet.method} fleet of {len(fleet.routes)}: K = {fleet.k} of {sc.n}", fontsize=10
    )
    ax.legend(loc="lower right", fontsize=7, framealpha=0.85)
    return save_figure(fig, path)


def save_fleet_report_figure(
    fleet: FleetPlan,
    flown_xy: Mapping[str, ArrayLike],
    report: Mapping[str, Any],
    path: str | Path,
) -> Path:
    """A fleet's flights over its plan: disks (sensors filled when any vehicle entered them),
    the missed disks outlined in red, and each route's planned path (broad, pale) and flown
    track (``flown_xy``: route id → ENU m; none for a route not flown) in that route's colour,
    as ``save_fleet_figure`` draws the plan."""
    sc = fleet.scenario
    fig = new_figure(6.4, 6.4)
    ax = fig.subplots()
    _draw_flown(ax, sc, report)
    for i, (vid, route, section) in enumerate(
        zip(fleet.ids, fleet.routes, report["routes"], strict=True)
    ):
        colour = f"C{i % 10}"
        draw_path(ax, route.waypoints_m, color=colour, lw=3.5, alpha=0.3)
        ax.plot(*route.scenario.start, marker="^", ms=7, color=colour, ls="none", zorder=4)
        ax.plot(*route.scenario.end, marker="s", ms=6, color=colour, ls="none", zorder=4)
        if vid in flown_xy:
            label = f"{vid}: K = {section['k_flown']} of {section['k_planned']}"
            draw_path(ax, flown_xy[vid], color=colour, lw=1.0, label=label)
        else:
            ax.plot([], [], color=colour, ls=":", label=f"{vid}: not flown")
    gap = report["min_separation_m"]
    ax.set_title(
        f"fleet flown: K = {report['k_flown']} of {report['k_planned']} planned ({sc.n} SNs)"
        + ("" if gap is None else f", closest {gap:.0f} m apart"),
        fontsize=9,
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=7, frameon=False)
    return save_figure(fig, path)


def save_trajectories_figure(plans: Sequence[Plan], path: str | Path, title: str) -> Path:
    """Several plans of one scenario side by side (the paper's Fig. 2)."""
    fig = new_figure(4.6 * len(plans), 4.8)
    axes = fig.subplots(1, len(plans), squeeze=False)
    for ax, plan in zip(axes[0], plans, strict=True):
        draw_scenario(ax, plan.scenario, plan.visited)
        draw_path(ax, plan.waypoints_m, plan.method, waypoints=plan.method == "greedy")
        name = style(plan.method)["label"]
        ax.set_title(f"{name}: K = {plan.k} of {plan.scenario.n}", fontsize=10)
    fig.suptitle(title)
    return save_figure(fig, path)


def draw_curves(
    ax, x: ArrayLike, curves: Mapping[str, ArrayLike], xlabel: str, title: str, n: int
) -> None:
    """K against ``x`` for each method on ``ax`` (markers thinned to about 15 per curve)."""
    x = np.asarray(x, float)
    every = max(1, len(x) // 15)
    for method, k in curves.items():
        ax.plot(x, np.asarray(k, float), markevery=every, ms=4, lw=1.3, **style(method))
    ax.axhline(n, color="0.7", lw=0.8, ls="-")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("number of visited SNs K")
    ax.set_ylim(0, n * 1.04)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")


def save_curves_figure(
    x: ArrayLike,
    panels: Sequence[tuple[str, Mapping[str, ArrayLike]]],
    path: str | Path,
    xlabel: str,
    title: str,
    n: int,
) -> Path:
    """One panel of K-versus-x curves per (panel title, curves) pair (the paper's Fig. 3)."""
    fig = new_figure(5.4 * len(panels), 4.2)
    axes = fig.subplots(1, len(panels), squeeze=False)
    for ax, (panel_title, curves) in zip(axes[0], panels, strict=True):
        draw_curves(ax, x, curves, xlabel, panel_title, n)
    fig.suptitle(title)
    return save_figure(fig, path)


def save_report_figure(
    plan: Plan, flown_xy: ArrayLike, report: Mapping[str, Any], path: str | Path
) -> Path:
    """A flight over its plan: disks (sensors filled when the flight entered them), the planned
    path, the flown track, the missed disks outlined in red, and the planned (``draw_scenario``)
    and estimated winds as arrows, both said in the title."""
    from mavplan.report import describe_wind, wind_summary
    from mavplan.wind import Wind

    sc = plan.scenario
    fig = new_figure(6.4, 6.4)
    ax = fig.subplots()
    _draw_flown(ax, sc, report)
    draw_path(ax, plan.waypoints_m, color="tab:blue", lw=3.5, alpha=0.45, label="planned path")
    draw_path(ax, flown_xy, color="tab:red", lw=1.0, label="flown track")
    t = report["flight_time_s"]  # None: never departed
    estimated = report.get("wind_estimated")
    if estimated is not None and estimated["speed_m_s"] > 0:
        w = Wind(**estimated)
        draw_wind(ax, w.velocity_m_s, f"estimated {describe_wind(w)}", corner=(0.36, 0.92))
    winds = wind_summary(report)
    ax.set_title(
        f"flown: K = {report['k_flown']} of {report['k_planned']} planned ({sc.n} SNs), "
        f"{'never departed' if t is None else f'{t:.0f} s'} (T = {sc.uav.flight_time_s:g} s), "
        f"max {report['max_ground_speed_m_s']:.1f} m/s" + (f"\nwind {winds}" if winds else ""),
        fontsize=9,
    )
    # below the axes: a flight covers the whole area, so any corner would hide part of it
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=7, frameon=False)
    return save_figure(fig, path)
