"""The least-power kernel answers the power report's problems as it did before it was made faster.

``tests/least_power_reference.py`` recorded every ``allocate_least_power`` call of three presets' reports
(at rest and in each current) and two simulator-like calls per problem, on main before the kernel set H's
off-diagonal once per reweighting, found max|H| once per pass and kept a branch's weight while its thrust
stood still (issue 24). Those are meant to change no bit, so every call is replayed on fresh work arrays
and compared byte for byte: thrusts, split, active set, the on-search flag and the return code.
"""

from __future__ import annotations

import numpy as np
import pytest

from studio.physics.box_qp import new_workspace, solve_box_qp, solve_box_qp_scaled
from studio.physics.power_allocation import (
    _allocate_least_power,
    _refused_before,
    new_reweight_memo,
    on_search_slot,
)
from tests import least_power_reference as reference


@pytest.fixture(scope="module")
def calls() -> list[dict]:
    return reference.load()


def test_the_reference_covers_the_reports_and_the_simulators_calls(calls) -> None:
    searched = [c for c in calls if bool(c["search"])]
    assert len(calls) > 250
    # Cold and warm starts, the floor of 0.1, the plain reweighting and the carried on-search answer.
    assert any(not np.any(c["split"]) for c in searched)
    assert any(np.any(c["split"]) for c in searched)
    assert any(float(c["floor_share"]) == 0.1 for c in searched)
    assert any(not bool(c["search"]) for c in calls)
    assert any(int(c["flag"]) == 1 for c in calls)
    # Against a current, some answers are the on-search's (the flag set on the way out).
    assert any(int(c["out_flag"]) == 1 for c in calls)
    assert {c["B"].shape[1] for c in calls} >= {8}


def test_every_recorded_call_gives_the_same_bits(calls) -> None:
    differ = []
    for i, call in enumerate(calls):
        got = reference.run(call)
        n = call["B"].shape[1]
        same = (
            int(got["code"]) == int(call["code"])
            and got["out_f_out"].tobytes() == call["out_f_out"].tobytes()
            and got["out_split"].tobytes() == call["out_split"].tobytes()
            and got["out_split_state"].tobytes() == call["out_split_state"].tobytes()
            and int(got["out_iwork"][on_search_slot(n)]) == int(call["out_flag"])
        )
        if not same:
            differ.append(i)
    assert not differ, f"{len(differ)} of {len(calls)} calls differ, first {differ[:5]}"


def test_the_box_qp_with_its_scale_given_is_the_box_qp() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(2, 17))
        M = rng.normal(size=(n + 3, n))
        H = M.T @ M + 1e-3 * np.eye(n)
        c = rng.normal(size=n) * 10.0
        lo = np.where(rng.random(n) < 0.5, 0.0, -rng.random(n))
        hi = rng.random(n) * 2.0
        x0 = rng.normal(size=n)
        results = []
        for scaled in (False, True):
            state, fwork, iwork = new_workspace(n)
            x = x0.copy()
            if scaled:
                it = solve_box_qp_scaled(
                    H, c, lo, hi, x, state, fwork, iwork, 10 * n + 50, False, np.abs(H).max()
                )
            else:
                it = solve_box_qp(H, c, lo, hi, x, state, fwork, iwork, 10 * n + 50, False)
            results.append((it, x.tobytes(), state.tobytes()))
        assert results[0] == results[1]


def test_a_memo_shared_by_the_calls_on_one_problem_gives_the_same_bits(calls) -> None:
    # The report's calls on one problem (wrench, B and tables) in the order it made them, sharing one memo
    # of their reweightings (``ReweightMemo``): starts, bounds and floors differ from call to call.
    problems: dict[bytes, list[dict]] = {}
    for call in calls:
        if bool(call["search"]) and int(call["flag"]) != 1:
            key = b"".join(call[k].tobytes() for k in ("tau", "B", "table_n", "table_w", "full_n"))
            problems.setdefault(key, []).append(call)
    assert len(problems) >= 10
    answered = 0
    refused = 0
    for group in problems.values():
        n = group[0]["B"].shape[1]
        for slots in (512, 4):  # a memo that fills up keeps answering what it holds
            memo = new_reweight_memo(n, slots)
            for call in group:
                args = [np.array(call[name], copy=True) for name in reference.ARGS]
                for k in (2, 14, 15, 16, 17):
                    args[k] = args[k].item()
                code = _allocate_least_power(*args, *memo)  # pyright: ignore[reportCallIssue]
                assert code == int(call["code"])
                assert args[9].tobytes() == call["out_f_out"].tobytes()
                assert args[10].tobytes() == call["out_split"].tobytes()
                assert args[11].tobytes() == call["out_split_state"].tobytes()
            if slots == 512:
                answered += int(memo.used[-1])
                refused += int(memo.refused_count[0])
    # The memo was filled (the later calls found answers in it: the report's own test of the bits is
    # ``tests/test_power_report_work.py``, every preset against the search without a memo), and it kept
    # bounds under which the wrench cannot be made, which the later calls' off-searches skipped (the
    # reference was recorded before they skipped anything).
    assert answered > 100
    assert refused > 10


def test_refused_bounds_rule_out_only_narrower_bounds_whose_answer_would_miss_more() -> None:
    refused = np.zeros((4, 5))
    refused[0] = [1.0, 2.0, 0.0, 3.0, 0.5]  # bounds on a 4-entry split, then the miss its answer had
    count = np.zeros(1, dtype=np.int64)
    hi = np.array([1.0, 1.5, 0.0, 3.0])
    assert not _refused_before(hi, 0.1, refused, count)  # nothing kept yet
    count[0] = 1
    assert _refused_before(hi, 0.1, refused, count)  # narrower everywhere, missed by more than asked
    assert not _refused_before(hi, 0.5, refused, count)  # the kept miss is not beyond what is allowed now
    assert not _refused_before(np.array([1.0, 1.5, 0.1, 3.0]), 0.1, refused, count)  # wider in one entry
    assert _refused_before(np.array([0.0, 0.0, 0.0, 0.0]), 0.1, refused, count)
