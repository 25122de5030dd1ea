"""Start the studio: ``serve`` opens a design in a ``Studio`` on a viser server and keeps it running."""

from __future__ import annotations

import os
import shutil
import signal
import threading
from pathlib import Path

import viser

from studio.io.resources import user_home
from studio.ui.origin_guard import guarded_server
from studio.vehicle.design import Design

__all__ = ["default_working_file", "serve"]


def serve(
    design: Design,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    design_path: str | None = None,
    explicit: bool = False,
    allowed_origins: tuple[str, ...] = (),
    stop: threading.Event | None = None,
) -> viser.ViserServer:
    """Start the studio on ``design`` and block until ``stop`` is set (or Ctrl-C).

    The design is autosaved: to ``design_path`` when one was given (``--design FILE`` opens and saves
    that file: nothing is written before the first edit, its header comments are kept and the first
    write leaves ``FILE.backup.yaml``), otherwise to a working file in the user's data folder, from
    which the next start resumes — a browser refresh or a server restart loses nothing. A file another
    studio has open is refused (``--design``) or, for the default working file, the next free one is
    used. Only pages served by the studio itself (or of ``allowed_origins``, for a deliberate remote
    setup) may connect.

    ``explicit``: ``design`` was asked for by name (``--preset``), so it is what opens, even when a working
    design would resume; that working design is kept — copied to ``<stem>.kept-<n>.yaml`` beside the
    working file and one Undo away — and every tab is told so.
    """
    from studio.ui.session import DesignSession
    from studio.ui.studio import Studio

    working = Path(design_path) if design_path else default_working_file()
    session = (
        DesignSession(design, working_file=working, designer_file=True)
        if design_path
        else DesignSession.resume(working, fallback=design)
    )
    if session.working_file != working.resolve():
        print(
            f"AUV Studio: {working} is open in another studio; this one works in {session.working_file}",
            flush=True,
        )
    working = session.working_file
    kept_note = None
    if explicit and not design_path and session.resumed_from is not None:
        session.resumed_from = None  # the design asked for opens, not the one that would resume
        previous = session.design
        if previous != design:
            kept = _keep_copy(working)
            session.apply(design, label=f"open {design.name}")
            kept_note = (
                f"{previous.name!r}, the working design the studio would have resumed, is kept: Undo "
                f"brings it back, and a copy is in {kept}"
            )
            print(f"AUV Studio: opened {design.name!r} as asked; {kept_note}", flush=True)
    if session.resumed_from is not None:
        print(
            f"AUV Studio: resumed your working design {session.design.name!r} from {working} (open the default "
            "vehicle from Files to start afresh)",
            flush=True,
        )
    server = guarded_server(host, port, allowed_origins=allowed_origins)
    studio = Studio(server, session, resumed_from=session.resumed_from)
    if kept_note is not None:
        note = kept_note

        @server.on_client_connect
        def _(client: viser.ClientHandle) -> None:
            client.add_notification(
                "Your working design is kept", note, color="blue", auto_close_seconds=20.0
            )

    print(
        f"AUV Studio: {session.design.name} at http://{host}:{server.get_port()}  (autosaving to {working}; "
        "Ctrl-C to stop)",
        flush=True,
    )
    stop = stop or threading.Event()
    restore = _stop_on_signals(stop)
    try:
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        studio.close()
        server.stop()
        session.close()
        restore()
    return server


def _keep_copy(working: Path) -> Path:
    """Copy the working file to the first free ``<stem>.kept-<n>.yaml`` beside it (a temporary file,
    then a rename, so the copy is whole or absent) and return the copy's path."""
    n = 1
    while (kept := working.with_name(f"{working.stem}.kept-{n}.yaml")).exists():
        n += 1
    partial = kept.with_name(kept.name + ".tmp")
    shutil.copyfile(working, partial)
    os.replace(partial, kept)
    return kept


#: After SIGTERM or Ctrl-C the studio has this long to close its threads before the process exits (s).
SHUTDOWN_S = 0.8


def _stop_on_signals(stop: threading.Event):
    """Make SIGTERM and Ctrl-C set ``stop`` and end the process within ``SHUTDOWN_S`` whatever it is doing
    (the design is saved after every change, so nothing is lost); return what restores the old handlers.
    Only the main thread can install handlers: a ``serve`` run on another thread is stopped by ``stop``."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def handler(signum, _frame) -> None:
        stop.set()
        deadline = threading.Timer(SHUTDOWN_S, os._exit, args=(128 + signum,))
        deadline.daemon = True
        deadline.start()

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGTERM, signal.SIGINT)}

    def restore() -> None:
        for sig, old in previous.items():
            signal.signal(sig, old)

    return restore


def default_working_file() -> Path:
    """Where the studio keeps the open design between runs ($AUV_STUDIO_HOME or ~/.auv-studio)."""
    return user_home() / "working-design.yaml"
