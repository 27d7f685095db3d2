"""Shared test fixtures: paths to the bundled data, a fresh workspace per test."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """An empty workspace folder for one test."""
    return tmp_path / "ws"


@pytest.fixture(autouse=True)
def _no_progress_bars(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CI", os.environ.get("CI", "true") or "true")


@pytest.fixture
def count_fallbacks(monkeypatch: pytest.MonkeyPatch) -> list[tuple[int, ...]]:
    """Coefficient shapes ``(n + 1, l, l)`` of every polynomial solved by LAPACK, not iterated."""
    from modaltool.ident import polyroots

    calls: list[tuple[int, ...]] = []
    original = polyroots.companion_eigenvalues

    def counting(a):
        calls.append(a.shape)
        return original(a)

    monkeypatch.setattr(polyroots, "companion_eigenvalues", counting)
    return calls
