"""A tab's edits of its selected thruster: by numbers, snap, mirror, rename, add, duplicate, delete.

Each is one undoable step through ``TabView._edit`` (a refusal is said in the tab's status line and the
Thrusters panel's note); the tab's methods of the same names call these.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from studio.ui.text import md_text
from studio.vehicle import edits
from studio.vehicle.design import Design

if TYPE_CHECKING:
    from studio.ui.tab import TabView

__all__ = [
    "add_thruster",
    "apply_numbers",
    "delete",
    "duplicate",
    "make_twin_mirror",
    "rename",
    "snap_selected",
]


def apply_numbers(tab: TabView, position, direction) -> None:
    name = tab.selected
    if name is None:
        return
    mirror = tab.thrusters.mirror.value
    moved: list[tuple[str, ...]] = []

    def change(design: Design) -> Design:
        new, names = edits.move_thruster(design, name, position, direction, mirror=mirror)
        moved[:] = [names]
        return new

    if tab._edit(change, f"set {name} by numbers"):
        tab._show_selection(force=True)
        tab.say(md_text(f"moved {' and '.join(moved[0])} by numbers" if moved else f"set {name}"))


def snap_selected(tab: TabView) -> None:
    name = tab.selected
    surface = tab.studio.surface
    if name is None or surface is None:
        return
    tab._edit(lambda d: edits.snap_to_hull(d, name, surface), f"snap {name} onto the hull")


def make_twin_mirror(tab: TabView) -> None:
    name = tab.selected
    if name is None:
        return
    twin: list[str] = []

    def change(design: Design) -> Design:
        new, other = edits.make_mirror_image(design, name)
        twin.append(other)
        return new

    if tab._edit(change, f"mirror {name}"):
        tab.say(md_text(f"{twin[0]} is now {name}'s mirror image"))


def rename(tab: TabView, new: str) -> None:
    old = tab.selected
    if old is None:
        return
    new = new.strip()
    if tab._edit(lambda d: edits.rename_thruster(d, old, new), f"rename {old} → {new}"):
        tab.select(new)


def add_thruster(tab: TabView) -> None:
    surface = tab.studio.surface
    like = tab.selected or tab.design.thruster_names[0]
    a = tab.analysis
    top = surface.cast(a.hull.centroid_m + [0.0, 0.0, -10.0], (0.0, 0.0, 1.0)) if surface else None
    point = (np.array(top.point_m) if top is not None else a.hull.centroid_m) + [0.0, 0.0, -0.01]
    made: list[str] = []

    def change(design: Design) -> Design:
        new, name = edits.add_thruster(design, like, point, (0.0, 0.0, 1.0))
        made.append(name)
        return new

    if tab._edit(change, "add a thruster on top"):
        tab.select(made[-1])
        tab.say(md_text(f"added {made[-1]} on top of the hull"))


def duplicate(tab: TabView) -> None:
    name = tab.selected
    surface = tab.studio.surface
    if name is None or surface is None:
        return
    made: list[edits.Duplicate] = []

    def change(design: Design) -> Design:
        new, copy = edits.duplicate_thruster(design, name, surface)
        made.append(copy)
        return new

    if tab._edit(change, f"duplicate {name}"):
        copy = made[-1]
        tab.select(copy.name)
        tab.say(md_text(copy.said))
        tab.thrusters.say_note(copy.said, refusal=False)


def delete(tab: TabView) -> None:
    name = tab.selected
    if name is None:
        return
    if tab._edit(lambda d: edits.delete_thruster(d, name), f"delete {name}"):
        tab.say(md_text(f"deleted {name}"))
