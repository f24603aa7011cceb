"""The benchmark harness runs (a smoke test: two tools, one kernel, a few states; `make bench` is the real run)."""
import shutil

import pytest

from verify.tests.conftest import build_target

pytestmark = pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")


def test_peer_harness_counts_and_checks_ours_and_hand(tmp_path):
    pytest.importorskip("mpmath")
    from verify.bench import peers
    build_target("build/double/libwip.so")   # generated/ up to date
    rs = peers.run(tools=("ours", "hand"), kernels=["id"], precisions=("double",), n_random=8, work=tmp_path,
                   log=lambda *_: None)
    assert [r.tool for r in rs] == ["ours", "hand", "ours", "hand"]
    for r in rs:
        assert r.ok, r.reason
        assert 10 < r.own["gcc"] < 1000 and r.libm["gcc"] > 0     # sin/cos: counted apart from own code
        assert r.err_random < 1e-13 and r.err_special < 1e-13, (r.tool, r.mode, r.err_random, r.err_special)
        assert r.warnings == 0
    assert "| id | folded | double | ours |" in peers.table(rs)


def test_unchecked_core_is_measured_against_the_unchecked_hand_floor(tmp_path):
    """ours-unchecked's x hand is against hand/id_unchecked.c (checks nothing), not the checked hand."""
    pytest.importorskip("mpmath")
    from verify.bench import peers
    build_target("build/double/libwip.so")
    rs = peers.run(tools=("ours-unchecked", "hand", "hand-unchecked"), kernels=["id"], precisions=("double",),
                   n_random=8, work=tmp_path, log=lambda *_: None)
    folded = {r.tool: r for r in rs if r.mode == "folded"}
    assert all(r.ok for r in folded.values()), [r.reason for r in folded.values()]
    assert not any(r.ok for r in rs if r.mode == "runtime" and r.tool != "hand")   # no run-time core
    for r in folded.values():
        assert r.err_random < 1e-13 and r.err_special < 1e-13, (r.tool, r.err_random, r.err_special)
    floor = folded["hand-unchecked"].own["gcc"]
    assert floor < folded["hand"].own["gcc"]                     # the checks cost the checked floor
    ratio = folded["ours-unchecked"].own["gcc"] / floor
    row = next(l for l in peers.table(rs).splitlines() if l.startswith("| id | folded | double | ours-unchecked |"))
    assert row.split("|")[9].strip() == f"{ratio:.2f}"
