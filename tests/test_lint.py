"""The linter passes on the whole repository (ruff; its configuration is in pyproject.toml,
not in scattered ``noqa`` comments)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

PROJECT = Path(__file__).resolve().parents[1]


def ruff() -> list[str]:
    beside = Path(sys.executable).with_name("ruff")
    found = str(beside) if beside.exists() else shutil.which("ruff")
    if found is None:
        pytest.fail("ruff is not installed: pip install -e '.[test]' installs it")
    return [found]


def test_ruff_finds_nothing():
    result = subprocess.run(ruff() + ["check", "--no-cache", "."], cwd=PROJECT,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]


def test_noqa_comments_are_few():
    """Exceptions live in pyproject.toml's per-file ignores; a noqa is for one line that
    needs it and says why."""
    count = sum(p.read_text().count("# noqa") for folder in ("src", "workflow", "tests", "benchmarks")
                for p in (PROJECT / folder).rglob("*.py"))
    assert count <= 15, count
