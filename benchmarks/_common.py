"""What the benchmarks share: the machine's load in words, printed beside every figure; the median of what
was measured; and the studio on the default vehicle, served on loopback as the browser benchmarks drive it.

Not a benchmark itself (no ``Usage:``): the scripts import it as ``benchmarks._common``, run from the
repository's root with ``PYTHONPATH=.`` as ``docs/development.md`` says.
"""

from __future__ import annotations

import os
import statistics
import tempfile
from pathlib import Path

__all__ = ["load_average", "median_measured", "serve_default_studio"]


def load_average() -> str:
    """The machine's 1, 5 and 15 minute load averages and its core count, as ``uptime`` says them."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} on {os.cpu_count()} cores"


def median_measured(values) -> float:
    """The median of the values that were measured (None and NaN are not; NaN when none was)."""
    known = [v for v in values if v is not None and v == v]
    return statistics.median(known) if known else float("nan")


def serve_default_studio():
    """The studio on the default vehicle, its working design and presets in a fresh temporary folder, served
    through the studio's own guarded server on a free loopback port: (studio, server, page URL)."""
    from studio.io.presets import load_preset
    from studio.ui.origin_guard import guarded_server
    from studio.ui.session import DesignSession
    from studio.ui.studio import Studio

    work = Path(tempfile.mkdtemp())
    server = guarded_server("127.0.0.1", 0)
    studio = Studio(
        server, DesignSession(load_preset(), working_file=work / "w.yaml"), user_presets_dir=work / "u"
    )
    return studio, server, f"http://127.0.0.1:{server.get_port()}"
