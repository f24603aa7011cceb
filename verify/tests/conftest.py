"""Shared fixtures: the parameter set and the compiled host libraries."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"


def build_target(target: str) -> Path:
    """Build a make target (a file under build/) if it is missing or stale."""
    subprocess.run(["make", "-s", "-C", str(ROOT), target], check=True)
    return ROOT / target


@pytest.fixture(scope="session")
def wip_params():
    from verify.reference import wip as wip_reference
    return wip_reference.load_params()


def tree_hash(folder: Path) -> str:
    """Digest of every file (name and bytes) below folder."""
    import hashlib
    h = hashlib.sha256()
    for f in sorted(folder.rglob("*")):
        if f.is_file():
            h.update(str(f.relative_to(folder)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def assert_generation_rejected(tmp_path: Path, files: dict[str, str], bad_file: str, key, reason: str,
                               modules=()):
    """Run the generator on parameter files ``files`` (name -> text): it must exit 2
    with one line naming ``bad_file`` and ``key`` and saying ``reason``, and
    leave its output folder exactly as it was."""
    import sys
    params = tmp_path / "params"
    params.mkdir()
    for name, text in files.items():
        (params / name).write_text(text)
    out = tmp_path / "generated"
    out.mkdir()
    (out / "sentinel.txt").write_text("untouched\n")
    before = tree_hash(out)
    cmd = [sys.executable, "-m", "derive.generate", "--params", str(params), "--out", str(out)]
    for m in modules:
        cmd += ["--module", m]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert str(params / bad_file) in lines[0]
    if key:
        assert f"key '{key}'" in lines[0]
    assert reason in lines[0]
    assert tree_hash(out) == before
    assert sorted(p.name for p in out.iterdir()) == ["sentinel.txt"]
