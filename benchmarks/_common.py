"""What the benchmarks share: the machine's load in words, printed beside every figure.

Not a benchmark itself (no ``Usage:``): the scripts import it as ``benchmarks._common``, run from the
repository's root with ``PYTHONPATH=.`` as ``docs/development.md`` says.
"""

from __future__ import annotations

import os

__all__ = ["load_average"]


def load_average() -> str:
    """The machine's 1, 5 and 15 minute load averages and its core count, as ``uptime`` says them."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} on {os.cpu_count()} cores"
