"""Record the least-power kernel's answers to the power report's own problems, to hold a faster kernel to them.

Usage: python -m tests.least_power_reference   (from the repository's root; writes
tests/data/least_power_reference.npz)

Run on the code whose answers are the reference (first run on main at a38cba9, before the kernel set H's
off-diagonal once per reweighting and kept a branch's weight while its thrust stood still, issue 24). For
three presets (the paper's oval, the heavy ROV, the paper's sphere), at rest and in each of their
currents, it records every ``allocate_least_power`` call the report makes (cold starts, warm starts from
every start and every switch-off trial, the floor of 0.1) with the answer, and from each case's problem
two calls as the simulator makes them: the plain reweighting alone (``search`` False), and a warm start
carried as the on-search's answer (the flag at ``on_search_slot``). The kernel is deterministic, so every
answer is compared byte for byte: thrusts, split, active set, flag and return code
(``tests/test_least_power_reference.py``). A preset's change is a new reference; the kernel's is what this
holds, so the inputs are recorded, not rebuilt from the presets.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from studio.io.presets import load_preset
from studio.physics import power_allocation
from studio.physics.power_allocation import ON_FLOOR, on_search_slot
from studio.vehicle.analysis import analyze, clear_caches

PATH = Path(__file__).parent / "data" / "least_power_reference.npz"
PRESETS = ("paper-oval-hover", "vectored-8-heavy-rov", "paper-sphere-hover")
#: The argument names of ``allocate_least_power``, in order (every array copied in and out).
ARGS = (
    "B",
    "wrench_weights",
    "regularization",
    "f_min",
    "f_max",
    "tau",
    "table_n",
    "table_w",
    "full_n",
    "f_out",
    "split",
    "split_state",
    "fwork",
    "iwork",
    "max_outer",
    "tolerance",
    "floor_share",
    "search",
)
#: What a call writes and the reference holds.
OUTPUTS = ("f_out", "split", "split_state", "iwork")


def _record_reports() -> list[dict]:
    """Every kernel call of the three presets' reports, with its inputs and outputs."""
    calls: list[dict] = []
    kernel = power_allocation.allocate_least_power

    def recording(*args):
        call = {name: np.array(a, copy=True) for name, a in zip(ARGS, args)}
        code = kernel(*args)
        call.update({f"out_{name}": np.array(args[ARGS.index(name)], copy=True) for name in OUTPUTS})
        call["code"] = np.array(code)
        calls.append(call)
        return code

    power_allocation.allocate_least_power = recording
    try:
        for name in PRESETS:
            clear_caches()
            _ = analyze(load_preset(name)).performance
    finally:
        power_allocation.allocate_least_power = kernel
    return calls


def _simulator_like(call: dict) -> list[dict]:
    """Two calls on ``call``'s problem as the simulator makes them, warm from its answer: the reweighting
    alone, and the answer carried as the on-search's (the flag set), with its floor."""
    out = []
    n = call["B"].shape[1]
    for search, flagged in ((False, False), (True, True)):
        c = {k: np.array(v, copy=True) for k, v in call.items() if not k.startswith("out_") and k != "code"}
        c["split"] = np.array(call["out_split"], copy=True)
        c["split_state"] = np.array(call["out_split_state"], copy=True)
        c["iwork"] = np.full(call["iwork"].shape, -1, dtype=np.int64)
        c["fwork"] = np.zeros_like(call["fwork"])
        c["search"] = np.array(search)
        if flagged:
            c["iwork"][on_search_slot(n)] = 1
            c["floor_share"] = np.array(0.0)
        elif not search:
            c["floor_share"] = np.array(ON_FLOOR)
        out.append(c)
    return out


def arguments(call: dict) -> list:
    """``allocate_least_power``'s arguments for ``call`` (its recorded ``ARGS``), on fresh copies: the three
    tables as one ``PowerTables`` (``power_allocation.power_tables``), the scalars as Python's."""
    args = [np.array(call[name], copy=True) for name in ARGS]
    for k in (2, 14, 15, 16, 17):
        args[k] = args[k].item()
    return [*args[:6], power_allocation.power_tables(*args[6:9]), *args[9:]]


def run(call: dict) -> dict:
    """Call the kernel on fresh copies of ``call``'s inputs; return what it wrote and its code."""
    args = arguments(call)
    code = power_allocation.allocate_least_power(*args)
    # The tables' three arguments are one in the call: the outputs sit two places earlier.
    got = {f"out_{name}": args[ARGS.index(name) - 2] for name in OUTPUTS}
    got["out_flag"] = got["out_iwork"][on_search_slot(call["B"].shape[1])]
    got["code"] = np.array(code)
    return got


def record() -> list[dict]:
    """The report's calls, then the simulator-like ones on the first cold call of each table."""
    calls = _record_reports()
    seen: set[bytes] = set()
    extra = []
    for call in calls:
        key = call["table_n"].tobytes()
        if key in seen:
            continue
        seen.add(key)
        for c in _simulator_like(call):
            c.update(run(c))
            extra.append(c)
    return calls + extra


#: What each call carries besides its tables and its work arrays (fresh: zeros, and -1 but the flag).
FIELDS = (
    "B",
    "wrench_weights",
    "regularization",
    "f_min",
    "f_max",
    "tau",
    "split",
    "split_state",
    "max_outer",
    "tolerance",
    "floor_share",
    "search",
    "flag",
    "out_f_out",
    "out_split",
    "out_split_state",
    "out_flag",
    "code",
)


def save(calls: list[dict]) -> None:
    """Write the calls stacked per table (the calls of one case share it), each table once."""
    groups: dict[bytes, list[dict]] = {}
    for call in calls:
        key = call["table_n"].tobytes() + call["table_w"].tobytes() + call["full_n"].tobytes()
        groups.setdefault(key, []).append(call)
    arrays: dict[str, np.ndarray] = {}
    for t, group in enumerate(groups.values()):
        n = group[0]["B"].shape[1]
        for name in ("table_n", "table_w", "full_n"):
            arrays[f"t{t}_{name}"] = group[0][name]
        for name in FIELDS:
            if name == "flag":
                values = [c["iwork"][on_search_slot(n)] for c in group]
            elif name == "out_flag":
                values = [c["out_iwork"][on_search_slot(n)] for c in group]
            else:
                values = [c[name] for c in group]
            arrays[f"t{t}_{name}"] = np.stack(values)
    arrays["tables"] = np.array(len(groups))
    np.savez_compressed(PATH, **arrays)  # pyright: ignore[reportArgumentType]


def load() -> list[dict]:
    """The recorded calls, each with its tables and fresh work arrays."""
    data = np.load(PATH)
    calls = []
    for t in range(int(data["tables"])):
        k = data[f"t{t}_B"].shape[0]
        for i in range(k):
            call = {name: data[f"t{t}_{name}"][i] for name in FIELDS}
            for name in ("table_n", "table_w", "full_n"):
                call[name] = data[f"t{t}_{name}"]
            n = call["B"].shape[1]
            call["f_out"] = np.zeros(n)
            call["fwork"] = np.zeros(power_allocation.least_power_fwork_size(n))
            call["iwork"] = np.full(power_allocation.least_power_iwork_size(n), -1, dtype=np.int64)
            call["iwork"][on_search_slot(n)] = call["flag"]
            calls.append(call)
    return calls


if __name__ == "__main__":
    recorded = record()
    save(recorded)
    print(f"{len(recorded)} calls -> {PATH} ({PATH.stat().st_size / 1024:.0f} KiB)")
