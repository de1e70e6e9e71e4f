"""Convex hulls are computed once per mesh and kept on disk: the same hull either way."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from attachments.robot import link_geometry
from attachments.robot.link_geometry import convex_hull


def test_a_cached_hull_is_the_computed_hull(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv(link_geometry.CACHE_VARIABLE, str(tmp_path))
    points = np.random.default_rng(3).normal(size=(200, 3))
    computed = convex_hull(points)
    files = list((tmp_path / "hulls").glob("*.npz"))
    assert len(files) == 1
    cached = convex_hull(points)
    assert np.array_equal(cached.vertices, computed.vertices)
    assert np.array_equal(cached.triangles, computed.triangles)
    assert len(computed.triangles) >= 4 and computed.vertices.shape[1] == 3


def test_an_unusable_cache_only_costs_time(tmp_path: Path, monkeypatch) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv(link_geometry.CACHE_VARIABLE, str(blocked))
    points = np.random.default_rng(4).normal(size=(50, 3))
    assert len(convex_hull(points).triangles) >= 4
    corrupt = tmp_path / "corrupt"
    monkeypatch.setenv(link_geometry.CACHE_VARIABLE, str(corrupt))
    first = convex_hull(points)
    for file in (corrupt / "hulls").glob("*.npz"):
        file.write_bytes(b"garbage")
    assert np.array_equal(convex_hull(points).vertices, first.vertices)
