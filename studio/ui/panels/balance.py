"""Make neutral and level, in the Components tab: propose one edit (``studio.vehicle.balance``), show it in
words with its re-analysed numbers, and apply it as one undoable step only when asked.

The proposal belongs to the design it was computed for: an edit anywhere (this tab, another, an undo)
withdraws it, so Apply never lands a proposal on a design it was not checked against.
"""

from __future__ import annotations

from collections.abc import Callable

import viser

from studio.errors import DesignError
from studio.ui.text import html_text
from studio.ui.widgets import NumberBox, read_boxes, set_if_changed
from studio.vehicle.balance import DEFAULT_BG_MARGIN_M, BalanceProposal, make_neutral_and_level
from studio.vehicle.component_edits import components
from studio.vehicle.design import Design

__all__ = ["AUTO_MOVE", "BalancePanel", "proposal_html"]

#: The "move" choice that lets the solver pick the component (the heaviest in water that fits).
AUTO_MOVE = "(the heaviest that fits)"

#: Edit label of an applied proposal (the undo history's entry).
EDIT_LABEL = "make neutral and level"


def proposal_html(p: BalanceProposal) -> str:
    """The proposal in words (its own text carries the re-analysed B − W, trim and BG), coloured: green for
    an edit to apply, grey for nothing to do, red when no placement can do it."""
    colour = {"none": "#555", "impossible": "#c0141c"}.get(p.action, "#1b7f37")
    lead = {"none": "Nothing to do: ", "impossible": "No placement can do it: "}.get(p.action, "Proposal: ")
    return (
        f'<div class="auv-balance-proposal auv-balance-{p.action}" style="color:{colour};font-size:0.85em;'
        f'overflow-wrap:anywhere"><b>{html_text(lead)}</b>{html_text(p.text)}</div>'
    )


class BalancePanel:
    """The make-neutral-and-level controls of one browser tab's Components tab."""

    def __init__(
        self,
        gui: viser.GuiApi,
        current: Callable[[], Design],
        edit: Callable[[Callable[[Design], Design], str], bool],
    ) -> None:
        self._current = current
        self._edit = edit
        self._proposal: BalanceProposal | None = None
        self._for: Design | None = None
        self.heading = gui.add_markdown("**Make neutral and level**")
        self.margin = NumberBox(
            gui,
            "BG at least (mm)",
            DEFAULT_BG_MARGIN_M * 1e3,
            unit="mm",
            decimals=1,
            hint="the CG must stay at least this far below the CB",
            minimum=0.0,
        )
        self.move = gui.add_dropdown(
            "move if only tilted",
            (AUTO_MOVE,),
            initial_value=AUTO_MOVE,
            hint="the component moved when the vehicle is neutral but not level",
        )
        self.propose = gui.add_button(
            "Propose neutral and level",
            hint="foam or ballast to neutral, placed so the vehicle rests level; or a component moved",
        )
        self.proposal = gui.add_html("", visible=False)
        self.accept = gui.add_button("Apply proposal", disabled=True, hint="one undoable edit")
        self.propose.on_click(lambda _e: self.make_proposal())
        self.accept.on_click(lambda _e: self.apply())

    def make_proposal(self) -> None:
        """Compute and show the proposal for the design as it is now (nothing changes yet)."""
        values, bad = read_boxes((self.margin,))
        if bad:
            self._show_text("nothing proposed: " + "; ".join(bad), refusal=True)
            return
        design = self._current()
        move = None if self.move.value == AUTO_MOVE else self.move.value
        try:
            p = make_neutral_and_level(design, bg_margin_m=values[0] * 1e-3, move=move)
        except (DesignError, ValueError) as err:
            self._show_text(f"nothing proposed: {err}", refusal=True)
            return
        self._proposal, self._for = p, design
        set_if_changed(self.proposal, "content", proposal_html(p))
        set_if_changed(self.proposal, "visible", True)
        set_if_changed(self.accept, "disabled", not p.possible)

    def apply(self) -> None:
        """Apply the shown proposal as one undoable edit, if the design is still the one it was made for."""
        p, base = self._proposal, self._for
        if p is None or base is None or not p.possible or p.design is None:
            return
        proposed = p.design

        def change(design: Design) -> Design:
            if design != base:
                raise DesignError("design", "changed since the proposal was made: propose again")
            return proposed

        if self._edit(change, EDIT_LABEL):
            self._withdraw("applied: " + p.text)

    def show(self, design: Design) -> None:
        """Follow the committed design: the move choices, and a proposal withdrawn once the design changed."""
        names = tuple(i.name for i in components(design))
        set_if_changed(self.move, "options", (AUTO_MOVE, *names))
        if self.move.value not in (AUTO_MOVE, *names):
            self.move.value = AUTO_MOVE
        if self._for is not None and design != self._for:
            self._withdraw("the design changed since this proposal: propose again")

    def _withdraw(self, why: str) -> None:
        self._proposal, self._for = None, None
        self._show_text(why, refusal=False)

    def _show_text(self, text: str, *, refusal: bool) -> None:
        set_if_changed(self.accept, "disabled", True)
        colour, lead = ("#c0141c", "Not applied: ") if refusal else ("inherit", "")
        set_if_changed(
            self.proposal,
            "content",
            f'<div class="auv-balance-proposal" style="color:{colour};font-size:0.85em;overflow-wrap:anywhere">'
            f"<b>{html_text(lead)}</b>{html_text(text)}</div>",
        )
        set_if_changed(self.proposal, "visible", True)
