"""A fleet in the still figure: agents as coloured dots with short trails, exits as stars.

Everything here reads a ``Fleet`` (plain lists of trajectories, ids, exits, arrival times and
the at-goal rule), so it can be drawn and tested from hand-made inputs as well as from a run.
At a time t each agent is a dot where it stands with its last ``TRAIL`` steps behind it; an
agent that has left through its exit is drawn no more. Without a time, each agent's whole path
is a thin line from a small square at its start. Ten colours cycle: up to ten agents get a
legend entry each, a crowd one entry and smaller dots.
"""

from __future__ import annotations

from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from caplan.render.scene import Fleet
from caplan.render.style import GOAL, INK, agent_colour

__all__ = [
    "MAX_NAMED",
    "TRAIL",
    "dot_points",
    "draw_fleet",
    "fleet_handles",
    "fleet_summary",
]

TRAIL = 6  # steps of trail behind each agent
MAX_NAMED = 10  # more agents than this: no entry per agent in the legend


def dot_points(fleet: Fleet, cell_pt: float) -> float:
    """An agent's dot diameter in points: most of a cell, smaller in a crowd, always seen."""
    top = 11.0 if fleet.size <= MAX_NAMED else 7.0
    return max(2.5, min(top, 0.9 * cell_pt))


def fleet_summary(fleet: Fleet, at: int | None = None) -> str:
    """``agents out k/N`` (at their goals with ``stay``), by ``at`` if given, and the makespan."""
    when = fleet.end_time if at is None else at
    word = "out" if fleet.leave else "at their goals"
    head = f"agents {word} {fleet.out_by(when)}/{fleet.size}" + (
        f" by t={at}" if at is not None else ""
    )
    span = "not every agent arrived" if fleet.makespan is None else str(fleet.makespan)
    return f"{head}, makespan {span}"


def _agent_label(fleet: Fleet, i: int) -> str:
    arrival = fleet.arrivals[i]
    if arrival is None:
        return f"{fleet.ids[i]}: did not arrive"
    return f"{fleet.ids[i]}: {'out' if fleet.leave else 'at its goal'} at t={arrival}"


def fleet_handles(fleet: Fleet, at: int | None) -> list[object]:
    """The legend entries of a fleet: its agents (a few by name), trails, exits, the tally."""
    handles: list[object] = []
    if fleet.size <= MAX_NAMED:
        for i in range(fleet.size):
            colour = agent_colour(i)
            handles.append(
                Line2D(
                    [],
                    [],
                    ls="",
                    marker="o",
                    mfc=colour,
                    mec=INK,
                    ms=7,
                    label=_agent_label(fleet, i),
                )
            )
    else:
        label = f"{fleet.size} agents (10 colours, repeating)"
        handles.append(
            Line2D([], [], ls="", marker="o", mfc=agent_colour(0), mec=INK, ms=5, label=label)
        )
    trail = f"trail: the last {TRAIL} steps" if at is not None else "each agent's path"
    handles.append(
        Line2D([], [], color=agent_colour(0), lw=2.0 if at is not None else 1.2, label=trail)
    )
    if at is None:
        handles.append(Line2D([], [], ls="", marker="s", mfc="white", mec=INK, ms=6, label="start"))
    handles.append(
        Line2D([], [], ls="", marker="*", mfc=GOAL, mec=INK, ms=12, label="exit (an agent's goal)")
    )
    handles.append(Line2D([], [], ls="", marker="", label=fleet_summary(fleet, at)))
    return handles


def draw_fleet(ax: Axes, fleet: Fleet, at: int | None, cell_pt: float) -> None:
    """Draw ``fleet`` on ``ax``: at ``at``, dots and trails; without it, every path."""
    dot = dot_points(fleet, cell_pt)
    for i in range(fleet.size):
        colour = agent_colour(i)
        if at is None:
            path = fleet.trajectories[i]
            xs, ys = [c[0] for c in path], [c[1] for c in path]
            ax.plot(xs, ys, color=colour, lw=1.2, alpha=0.85, zorder=5, solid_capstyle="round")
            ax.plot(
                xs[0], ys[0], ls="", marker="s", ms=dot * 0.6, mfc="white", mec=colour, zorder=6
            )
            continue
        trail = fleet.trail(i, at, TRAIL)
        if len(trail) > 1:
            ax.plot(
                [c[0] for c in trail],
                [c[1] for c in trail],
                color=colour,
                lw=max(1.0, dot * 0.3),
                alpha=0.7,
                solid_capstyle="round",
                zorder=5,
            )
        here = fleet.position_at(i, at)
        if here is not None:
            ax.plot(*here, ls="", marker="o", ms=dot, mfc=colour, mec=INK, mew=0.6, zorder=8.5)
    exit_size = 14.0 if len(fleet.exits) <= 20 else 8.0
    for cell in fleet.exits:
        ax.plot(
            *cell,
            ls="",
            marker="*",
            ms=exit_size,
            mfc=GOAL,
            mec=INK,
            mew=0.9,
            zorder=8,
            clip_on=False,
        )
