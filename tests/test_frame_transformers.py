"""A raster's coordinate frame makes its pyproj transformers once per pair of CRSs, when first used.

Each Transformer costs PROJ an operation search (about 30 ms); every RasterSurface with a CRS made three at
construction, 10 s of the test suite. They are now made lazily and shared, which is safe across threads
(pyproj >= 3.1 gives each thread its own PROJ object): the conversions are the same floats either way.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

pyproj = pytest.importorskip("pyproj")

from rmdijkstra.surfaces import frame as frame_module  # noqa: E402
from rmdijkstra.surfaces.frame import CoordinateFrame, local_projection  # noqa: E402


@pytest.fixture
def counted(monkeypatch):
    """How many Transformers pyproj was asked to make, with the frame's cache emptied first."""
    made = []
    real = pyproj.Transformer.from_crs

    def from_crs(*args, **kwargs):
        made.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(pyproj.Transformer, "from_crs", from_crs)
    frame_module.shared_transformer.cache_clear()
    yield made
    frame_module.shared_transformer.cache_clear()


def test_frames_make_no_transformer_until_used_and_share_them(counted):
    crs = pyproj.CRS("EPSG:4269")  # NAD83: its way back from the plane is not the way to WGS84
    plane = local_projection(crs, 10.0, 45.0)
    frames = [CoordinateFrame(crs, plane) for _ in range(5)]
    assert counted == []  # none made at construction
    x, y = frames[0].to_plane(np.array([10.0, 10.5]), np.array([45.0, 45.2]))
    for frame in frames[1:]:
        assert np.array_equal(frame.to_plane(np.array([10.0, 10.5]), np.array([45.0, 45.2]))[0], x)
    assert len(counted) == 1  # one, shared by the five
    lon, lat = frames[3].from_plane(x, y)
    np.testing.assert_allclose(lon, [10.0, 10.5], rtol=0, atol=1e-9)
    np.testing.assert_allclose(lat, [45.0, 45.2], rtol=0, atol=1e-9)
    frames[4].to_lonlat(x, y)
    assert len(counted) == 3  # to the plane, back, and to WGS84


def test_a_shared_transformer_gives_every_thread_the_serial_floats():
    crs = pyproj.CRS("EPSG:4326")
    frame = CoordinateFrame(crs, local_projection(crs, -123.0, 49.0))
    rng = np.random.default_rng(3)
    batches = [(rng.uniform(-124, -122, 2000), rng.uniform(48, 50, 2000)) for _ in range(8)]
    serial = [frame.to_plane(lon, lat) for lon, lat in batches]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda batch: frame.to_plane(*batch), batches))
    for (sx, sy), (tx, ty) in zip(serial, threaded):
        assert np.array_equal(sx, tx) and np.array_equal(sy, ty)
