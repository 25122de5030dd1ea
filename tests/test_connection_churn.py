"""A burst of browser tabs opening and closing: the next tab still gets its GUI promptly, and the views of the
tabs that left are released at once — the studio keeps exactly one view per open tab. Over real websockets."""

from __future__ import annotations

import gc
import threading
import time

from studio.ui.tab import TabView

from .viser_client import ViserClient, wait_for

CHURN = 500
CONNECTORS = 10
#: How long each churned tab stays open (s).
STAY_S = 0.2


def _views_alive() -> int:
    gc.collect()
    return sum(isinstance(o, TabView) for o in gc.get_objects())


def test_a_burst_of_connections_neither_stalls_the_next_tab_nor_leaks_views(studio) -> None:
    url = f"ws://127.0.0.1:{studio.server.get_port()}"
    keep = ViserClient(url)  # one tab stays open throughout
    assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0)
    errors: list[BaseException] = []

    def churn(n: int) -> None:
        try:
            for _ in range(n):
                # Connect, report the camera (a tab), stay a moment and leave — as a page reloaded over
                # and over does: most leave before their view is built, some while it is.
                tab = ViserClient(url)
                time.sleep(STAY_S)
                tab.close()
        except BaseException as err:  # noqa: BLE001 - reported by the assertion below
            errors.append(err)

    threads = [threading.Thread(target=churn, args=(CHURN // CONNECTORS,)) for _ in range(CONNECTORS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    fresh = ViserClient(url, decode=True)
    # The next tab gets its GUI (the Undo button) within a bound that only a queue of builds would break.
    got_gui = wait_for(lambda: fresh.gui_uuid("GuiButtonGroupMessage", "edit") is not None, timeout_s=5.0)
    built = wait_for(lambda: fresh.gui_uuid("GuiButtonGroupMessage", "edit") is not None, timeout_s=120.0)
    assert built
    assert got_gui, "the next tab waited more than 5 s for its GUI after the burst"
    assert wait_for(lambda: len(studio.tabs) == 2, timeout_s=60.0)
    assert wait_for(lambda: _views_alive() == 2, timeout_s=60.0), f"{_views_alive()} views for 2 open tabs"
    fresh.close()
    keep.close()
    assert wait_for(lambda: not studio.tabs and _views_alive() == 0, timeout_s=60.0)
