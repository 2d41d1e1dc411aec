"""Obstacles a path must not enter: polygons (shapely), or a rule ``inside(x, y)``.

Free space is closed: a path may run along an obstacle's boundary and
through its corners, not into its interior. Polygons are tested exactly: a
segment is blocked when it meets the interior of a polygon (shapely's
``relate_pattern`` on the candidates an ``STRtree`` finds, after numpy has
screened out the segments clear of every part's bounding circle and taken as
blocked those into a part's inner circle), and a point when the polygon
contains it (boundary excluded). Among many polygons, a long segment is not
handed to the tree whole (its box would hold most of them): the tree is asked
for the parts near each of its pieces, from both ends inwards, in rounds that
stop as soon as the segment is found blocked, so that a complete graph's
long edges among thousands of obstacles cost what their few near parts do.
A rule is a user's function, tested where it can be, at points: a segment is
checked at its ends and at points no further apart than :data:`RULE_STEP` of
the workspace, so an obstacle thinner than that can be stepped over (say so
in a rule's docstring; give a polygon where it matters).
"""

from __future__ import annotations

import numpy as np

from .._held_warnings import warn as held_warn
from .._validation import number_text, point_text, shown
from ..errors import InvalidTypeError, InvalidValueError
from ..surfaces.frame import LONGITUDES, RIGHT_ANGLE
from ._along import chunks, pieces_per_segment, points_along
from .polygons_in import LONLAT_CRS_MEMBER, from_lonlat, read_polygons

__all__ = ["Obstacles", "as_obstacles", "RULE_STEP"]

#: A rule's segments are checked at points this fraction of the workspace apart at most.
RULE_STEP = 1e-3
# Segments whose ends are closer than this fraction of the workspace are points.
_POINT_LENGTH = 1e-15
# Gaps wider than this fraction of the workspace need no finer lattice than the terrain does.
_WIDE_PASSAGE = 0.05
# Up to this many polygons, segments are screened against each one's bounding circle before shapely tests them.
_CIRCLE_PARTS = 16
# The circles are widened by this fraction, so that rounding never screens out a segment that touches one.
_CIRCLE_MARGIN = 1e-9
# Obstacles named in a message, at most.
_NAMED = 5
# Up to this many parts, a walled-off end is found from the free space's regions (seconds among 50,000 parts).
_WALLED_PARTS = 2000
# Segments per call of shapely's predicates (their linestrings take about 200 bytes each).
_CHUNK = 1 << 17
# Among more parts than _CIRCLE_PARTS, a segment is asked of the tree in pieces whose box holds about this
# many parts, on average over the polygons' box: a long edge's box would hold most of them.
_PIECE_PARTS = 64
# Pieces asked of the tree per round, at most (a box is about 100 bytes; a round's pairs a few times more).
_ROUND_PIECES = 1 << 16


class Obstacles:
    """Obstacles in the planner's plane: polygons, or a rule.

    Attributes
    ----------
    kind : {"polygons", "rule", "mask"}
    count : int or None
        How many obstacles: the polygons (of a union, its parts), a mask's connected regions of cells;
        None for a rule.
    geometry : shapely Polygon or MultiPolygon, or None
        The polygons' union (None for a rule or a mask).
    sources : tuple of (P,) object arrays, or None
        The polygons as given and what the user calls each ("feature 3", "item 1"), for messages.
    masked : RasterSurface or None
        A mask's raster with its obstacle cells made impassable, as no-data is: the planner plans on it,
        so that every method (the geodesic too) keeps out of them exactly.
    """

    def __init__(
        self,
        kind: str,
        *,
        geometry=None,
        rule=None,
        workspace: float = 1.0,
        masked=None,
        unmasked=None,
        count: int | None = None,
        sources=None,
    ) -> None:
        self.kind, self.geometry, self._rule, self._workspace = kind, geometry, rule, workspace
        self.sources = sources
        self._free_known: dict = {}  # the free space's regions, by bounds (walls_apart)
        self.masked, self._unmasked = masked, unmasked
        if kind == "mask":
            self.count = count
        elif geometry is not None:
            import shapely

            parts = shapely.get_parts(geometry)
            self._parts = parts
            self.count = len(parts)
            self._tree = shapely.STRtree(parts)
            shapely.prepare(parts)
            shapely.prepare(geometry)
            self._envelope = shapely.bounds(geometry)  # (xmin, ymin, xmax, ymax)
            # Each part's circle about its box's centre through its farthest vertex: a segment clear of
            # every circle is clear of every polygon, which numpy tells faster than shapely.
            boxes = shapely.bounds(parts)
            self._centres = 0.5 * (boxes[:, :2] + boxes[:, 2:])
            vertices, owner = shapely.get_coordinates(shapely.get_exterior_ring(parts), return_index=True)
            reach = np.zeros(len(parts))
            np.maximum.at(reach, owner, np.hypot(*(vertices - self._centres[owner]).T))
            self._radii = reach * (1.0 + _CIRCLE_MARGIN)
            # ... and the circle about that centre inside the part (none where the centre is outside it, or
            # in a hole): a segment that enters it is blocked, surely.
            centres = shapely.points(self._centres)
            with np.errstate(divide="ignore", invalid="ignore"):  # (GEOS on a sliver of a union)
                inner = np.where(
                    shapely.contains(parts, centres), shapely.distance(centres, shapely.boundary(parts)), 0.0
                )
            self._inner_radii = inner * (1.0 - _CIRCLE_MARGIN)
            # Pieces of segments are about this long (each one's box holds about _PIECE_PARTS parts), and their
            # boxes are widened by rounding's reach at these coordinates, so that they cover the segment.
            xmin, ymin, xmax, ymax = self._envelope
            self._piece = float(np.sqrt(_PIECE_PARTS * (xmax - xmin) * (ymax - ymin) / len(parts)))
            self._widen = _CIRCLE_MARGIN * (float(np.abs(self._envelope).max()) + workspace)
        else:
            self.count = None

    def __repr__(self) -> str:
        if self.kind == "mask":
            return f"Obstacles({self.count} region(s) of raster cells)"
        return f"Obstacles({self.count} polygon(s))" if self.kind == "polygons" else "Obstacles(a rule inside(x, y))"

    def narrowest_gap(self, bounds) -> float:
        """The narrowest gap between two polygons, in the plane's units, that a geodesic's global stage must
        resolve; inf where there is none narrower than :data:`_WIDE_PASSAGE` of the workspace (or fewer than
        two polygons, or only parts that touch)."""
        import shapely

        if self.kind != "polygons":
            return np.inf
        assert self.count is not None  # polygons are counted (__init__)
        if self.count < 2:
            return np.inf
        first, second = self._tree.query(self._parts, predicate="dwithin", distance=_passage_reach(bounds))
        apart = first < second
        if not apart.any():
            return np.inf
        with np.errstate(divide="ignore", invalid="ignore"):  # (GEOS on a sliver of a union)
            gap = float(shapely.distance(self._parts[first[apart]], self._parts[second[apart]]).min())
        return gap if gap > 0.0 else np.inf  # (touching parts of a union: no passage between them)

    def walls_apart(self, start, goal, bounds) -> str:
        """Why ``start`` and ``goal`` (plane points) cannot be joined in ``bounds`` whatever the method and its
        resolution, where polygons wall one off (the free space, closed, falls apart between them): the one
        enclosed and the obstacles round it, named as the user gave them; "" where they do not.

        Up to :data:`_WALLED_PARTS` parts, the free space's regions tell (walls against the bounds' edge too);
        among more, whose free space takes seconds to compute, only a hole of one part closed round an end does.
        """
        import shapely

        if self.kind != "polygons" or bounds is None:
            return ""
        ends = np.array([start, goal], float)
        assert self.count is not None  # polygons are counted (__init__)
        found = self._regions_apart(ends, bounds) if self.count <= _WALLED_PARTS else self._hole_apart(ends)
        if found is None:
            return ""
        which, enclosure, enclosed = found
        polygons, names = (
            self.sources
            if self.sources is not None
            else (self._parts, np.array([f"part {i}" for i in range(len(self._parts))], dtype=object))
        )
        # The obstacles on its outline (not the islands inside it), in the order given.
        outline = shapely.union_all(shapely.get_exterior_ring(shapely.get_parts(enclosure)))
        around = list(dict.fromkeys(names[shapely.intersects(polygons, outline)]))
        listed = ", ".join(name for name in around[:_NAMED] if name != "the geometry") + (
            f" and {len(around) - _NAMED} more" if len(around) > _NAMED else ""
        )
        them = f"obstacle{'s' if len(around) > 1 else ''} {listed}" if listed else "the obstacle"
        end, other = ("start", "goal")[which], ("goal", "start")[which]
        point = tuple(float(v) for v in ends[which])
        if enclosed:
            return (
                f"the {end} {point} is enclosed by {them}: no path reaches it, at any resolution or samples; "
                "move it out, or open a gap in the obstacle"
            )
        return (
            f"the {end} {point} is walled off from the {other} by {them} and the bounds' edge: no path reaches "
            "it, at any resolution or samples; move it, widen the bounds, or open a gap"
        )

    def _regions_apart(self, ends: np.ndarray, bounds):
        """(which end, its free region, whether the region keeps off the bounds' edge) where the ends (2, 2) lie
        in different regions of the free space; else None."""
        import shapely

        region, free, label = self._free_regions(tuple(float(v) for v in bounds))
        held = [label[shapely.covers(free, end)] for end in shapely.points(ends)]
        if not all(len(h) for h in held) or np.intersect1d(*held).size:
            return None
        # The end whose region keeps off the bounds' edge is the one enclosed (if both do, the goal).
        edge = shapely.boundary(region)
        regions = [shapely.union_all(free[np.isin(label, h)]) for h in held]
        enclosed = [not shapely.intersects(r, edge) for r in regions]
        which = 0 if enclosed[0] and not enclosed[1] else 1
        return which, regions[which], enclosed[which]

    def _hole_apart(self, ends: np.ndarray):
        """(which end, the hole round it, True) where one end (2, 2) lies in a hole of a part that the other
        end is not in; else None."""
        import shapely

        points = shapely.points(ends)
        holes = []
        for point in points:  # (two ends, and the holes of the few parts whose box holds each)
            rings = [ring for part in self._parts[self._tree.query(point)] for ring in part.interiors]
            filled = shapely.polygons(rings) if rings else np.empty(0, object)
            holes.append(filled[shapely.covers(filled, point)] if rings else filled)
        for which in (1, 0):  # the goal first
            for hole in holes[which]:
                if not shapely.covers(hole, points[1 - which]):
                    return which, hole, True
        return None

    def _free_regions(self, bounds: tuple):
        """The bounds' box, the parts of the free space in it, and a label per part (parts that touch, where
        obstacles meet at a corner a path may pass, share one): kept per bounds, for a batch's failures."""
        import shapely
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        known = self._free_known
        if bounds not in known:
            region = shapely.box(bounds[0], bounds[2], bounds[1], bounds[3])
            free = shapely.get_parts(shapely.difference(region, self.geometry))
            first, second = shapely.STRtree(free).query(free, predicate="intersects")
            label = connected_components(coo_matrix((np.ones(len(first)), (first, second)), shape=(len(free),) * 2))[1]
            known[bounds] = region, free, label
        return known[bounds]

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(same shape) bool: inside an obstacle (its boundary is free)."""
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        if self.kind == "rule":
            return self._ruled(x.ravel(), y.ravel()).reshape(x.shape)
        if self.kind == "mask":  # on a cell the mask made impassable (the raster's own no-data aside)
            return ~self.masked.passable(x, y) & self._unmasked.passable(x, y)
        import shapely

        return shapely.contains_xy(self.geometry, x.ravel(), y.ravel()).reshape(x.shape)

    def blocks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(E,) bool: the segments ``a[e] -> b[e]`` ((E, 2) float each) that enter an obstacle's interior."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        if self.kind == "rule":
            return self._rule_blocks(a, b)
        if self.kind == "mask":
            return self.masked.blocked_segments(a, b)
        blocked = np.zeros(len(a), bool)
        for start in range(0, len(a), _CHUNK):
            part = slice(start, start + _CHUNK)
            blocked[part] = self._polygon_blocks(a[part], b[part])
        return blocked

    def _polygon_blocks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        import shapely

        blocked = np.zeros(len(a), bool)
        # The polygons' box first: on a search's hot path most segments miss it, and then nothing else runs.
        envelope = self._envelope
        near = np.flatnonzero(((np.minimum(a, b) <= envelope[2:]) & (np.maximum(a, b) >= envelope[:2])).all(axis=1))
        if not len(near):
            return blocked
        a, b = a[near], b[near]
        point = np.hypot(*(b - a).T) <= _POINT_LENGTH * self._workspace
        if point.any():
            blocked[near[point]] = self.contains(a[point, 0], a[point, 1])
        close, surely = self._screened(a, b)
        blocked[near[surely & ~point]] = True
        segments = np.flatnonzero(~point & close & ~surely)
        if not len(segments):
            return blocked
        if len(self._parts) > _CIRCLE_PARTS:
            blocked[near[segments]] = self._marched(a[segments], b[segments])
            return blocked
        lines = shapely.linestrings(np.stack([a[segments], b[segments]], axis=1))
        line, polygon = self._tree.query(lines, predicate="intersects")
        if len(line):
            # The line's interior meets the polygon's: it enters it (touching a boundary or corner does not).
            enters = shapely.relate_pattern(lines[line], self._parts[polygon], "T********")
            blocked[near[segments[np.unique(line[enters])]]] = True
        return blocked

    def _marched(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(E,) bool: the segments that enter a part, found by asking the tree for the parts near their pieces.

        Each segment's stretch inside the polygons' (widened) box is cut into pieces about ``self._piece``
        long, taken from both ends inwards (its first, its last, its second, ...), a few more each round; a
        segment found blocked is asked no more. The
        parts whose box meets a piece's (widened) box are screened by their circles, and shapely tests the
        whole segment against those left: the same exact test, on the same parts that can matter, as asking
        the tree of the segment whole.
        """
        import shapely

        enter, leave = self._inside_envelope(a, b)
        d = b - a
        # Only the stretch inside the box has parts near it: a long edge past a small cluster is cut there only.
        pieces = np.where(
            leave >= enter, pieces_per_segment(a + enter[:, None] * d, a + leave[:, None] * d, self._piece), 0
        )
        blocked = np.zeros(len(a), bool)
        done, width = 0, 1  # pieces asked of each segment so far, and how many more this round
        while True:
            alive = np.flatnonzero(~blocked & (pieces > done))
            if not len(alive):
                return blocked
            width = max(1, min(width, _ROUND_PIECES // len(alive)))
            counts = np.minimum(pieces[alive], done + width) - done
            owner = np.repeat(alive, counts)
            rank = done + np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
            total = pieces[owner]
            index = np.where(rank % 2 == 0, rank // 2, total - 1 - rank // 2)  # from both ends inwards
            origin, span = enter[owner], (leave[owner] - enter[owner]) / total
            first = a[owner] + (origin + index * span)[:, None] * d[owner]
            second = a[owner] + (origin + (index + 1) * span)[:, None] * d[owner]
            low, high = np.minimum(first, second) - self._widen, np.maximum(first, second) + self._widen
            piece, part = self._tree.query(shapely.box(low[:, 0], low[:, 1], high[:, 0], high[:, 1]))
            key = np.unique(owner[piece].astype(np.int64) * len(self._parts) + part)
            segment, part = key // len(self._parts), key % len(self._parts)
            close, surely = self._pairs_screened(a[segment], b[segment], part)
            blocked[segment[surely]] = True
            exact = close & ~blocked[segment]
            if exact.any():
                segment, part = segment[exact], part[exact]
                ids, where = np.unique(segment, return_inverse=True)
                lines = shapely.linestrings(np.stack([a[ids], b[ids]], axis=1))
                # The line's interior meets the polygon's: it enters it (touching a boundary or corner does not).
                enters = shapely.relate_pattern(lines[where], self._parts[part], "T********")
                blocked[segment[enters]] = True
            done, width = done + width, 2 * width

    def _inside_envelope(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(E,) float each: where (0 to 1 along it) each segment enters and leaves the polygons' box, widened by
        rounding's reach (slab clipping; leave < enter where it misses the box)."""
        low, high = self._envelope[:2] - self._widen, self._envelope[2:] + self._widen
        d = b - a
        with np.errstate(divide="ignore", invalid="ignore"):  # (a side parallel to an axis: inside or not at all)
            one, two = (low - a) / d, (high - a) / d
        flat = d == 0
        inside = (a >= low) & (a <= high)
        near = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(one, two))
        far = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(one, two))
        return np.maximum(near.max(axis=1), 0.0), np.minimum(far.min(axis=1), 1.0)

    def _pairs_screened(self, a: np.ndarray, b: np.ndarray, part: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(E,) bool each, for the segments ``a[e] -> b[e]`` against the parts ``part[e]``: those that pass
        within the part's outer circle (they may meet it), and those that pass within its inner circle (they
        surely do)."""
        d = b - a
        squared = np.maximum(np.einsum("ij,ij->i", d, d), np.finfo(float).tiny)
        offset = self._centres[part] - a
        t = np.clip(np.einsum("ij,ij->i", offset, d) / squared, 0.0, 1.0)
        gap = t[:, None] * d - offset
        distance = np.einsum("ij,ij->i", gap, gap)
        return distance <= self._radii[part] ** 2, distance < self._inner_radii[part] ** 2

    def _screened(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(E,) bool each, for segments whose box meets the polygons': those that may meet a polygon (where
        there are few, :data:`_CIRCLE_PARTS`, those that pass within a part's outer circle; else all), and those
        that surely do (they pass within a part's inner circle). Only the rest need shapely's exact test."""
        surely = np.zeros(len(a), bool)
        if len(self._radii) > _CIRCLE_PARTS:
            return ~surely, surely
        d = b - a
        squared = np.maximum(np.einsum("ij,ij->i", d, d), np.finfo(float).tiny)
        # Every segment against every part's circles at once (E, P): the nearest point of each segment to each
        # centre, and its squared distance.
        offset = self._centres[None, :, :] - a[:, None, :]
        t = np.clip(np.einsum("epc,ec->ep", offset, d) / squared[:, None], 0.0, 1.0)
        gap = t[:, :, None] * d[:, None, :] - offset
        distance = np.einsum("epc,epc->ep", gap, gap)
        return (distance <= self._radii**2).any(axis=1), (distance < self._inner_radii**2).any(axis=1)

    def _rule_blocks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A rule's segments, checked at their ends and at points :data:`RULE_STEP` of the workspace apart."""
        steps = pieces_per_segment(a, b, RULE_STEP * self._workspace)
        blocked = np.zeros(len(a), bool)
        for part in chunks(steps):  # a complete graph's long edges take a thousand points each
            owner, _, points = points_along(a[part], b[part], steps[part])
            np.logical_or.at(blocked[part], owner, self._ruled(points[:, 0], points[:, 1]))
        return blocked

    def _ruled(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        try:
            inside = self._rule(x, y)
        except Exception as error:  # noqa: BLE001 - whatever the user's rule raises, say where it came from
            raise InvalidValueError(f"{shown('obstacles')}(x, y) raised {type(error).__name__}: {error}") from None
        inside = np.asarray(inside)
        if inside.shape != x.shape or inside.dtype != bool:
            raise InvalidValueError(
                f"{shown('obstacles')}(x, y) must return a bool array of the points' shape {x.shape}, "
                f"got {inside.dtype} of shape {inside.shape}"
            )
        return inside


def as_obstacles(value, bounds=None, frame=None, surface=None) -> Obstacles | None:
    """The ``obstacles=`` a user gave, checked: None, a shapely geometry (or anything with
    ``__geo_interface__``, or a sequence of them), a callable ``inside(x, y) -> bool array``, or a boolean
    mask of a raster ``surface``'s cells (aligned with its elevation as given, True on obstacles).

    Invalid polygons are repaired with shapely's ``make_valid`` (with a warning); obstacles entirely
    outside ``bounds`` (xmin, xmax, ymin, ymax, in the plane) are a warning too: they change nothing;
    but on a projected raster, obstacles outside it that fall inside read as WGS 84 longitude and
    latitude are refused, with how to mark them (:data:`~rmdijkstra.limits.polygons_in.LONLAT_CRS_MEMBER`).
    A GeoJSON ``crs`` member is honoured (:mod:`~rmdijkstra.limits.polygons_in`).
    With a geographic raster's ``frame`` they are given in its longitudes and latitudes, and brought
    into the plane (a polygon's vertices; its sides, straight in the plane, stand for the short
    geodesics between them).
    """
    if value is None or isinstance(value, Obstacles):  # checked and in the plane already
        return value
    extent = 1.0 if bounds is None else float(max(bounds[1] - bounds[0], bounds[3] - bounds[2]))
    if isinstance(value, np.ndarray) and value.dtype != object and not hasattr(value, "__geo_interface__"):
        return _mask(value, surface)  # (an object array holds geometries, as shapely's vectorised functions give)
    if callable(value) and not hasattr(value, "__geo_interface__"):
        rule = value if frame is None else (lambda x, y: value(*frame.from_plane(x, y)))
        obstacles = Obstacles("rule", rule=rule, workspace=extent)
        probe = np.zeros(2) if bounds is None else np.array([bounds[0], bounds[2]], float)
        obstacles.contains(probe[:1], probe[1:])  # a wrong signature or return fails here, clearly
        return obstacles
    import shapely

    geometry, sources, marked = read_polygons(value, getattr(getattr(surface, "frame", None), "crs", None), marked=True)
    if frame is not None:
        _check_lonlat(*sources)
        to_plane = lambda xy: np.column_stack(frame.to_plane(xy[:, 0], xy[:, 1]))  # noqa: E731
        geometry, sources = shapely.transform(geometry, to_plane), (shapely.transform(sources[0], to_plane), sources[1])
    if bounds is not None:
        region = shapely.box(bounds[0], bounds[2], bounds[1], bounds[3])
        if not shapely.intersects(geometry, region):
            _outside(geometry, bounds, region, surface, marked)
    return Obstacles("polygons", geometry=geometry, workspace=extent, sources=sources)


def _check_lonlat(polygons: np.ndarray, names: np.ndarray) -> None:
    """On a geographic raster, refuse the first vertex that is no longitude and latitude, naming its obstacle
    (most often [lat, lon] positions: GeoJSON's are [lon, lat], whatever the crs member's axis order)."""
    import shapely

    coordinates, owner = shapely.get_coordinates(polygons, return_index=True)
    lon, lat = coordinates[:, 0], coordinates[:, 1]
    bad = np.flatnonzero(~((LONGITUDES[0] <= lon) & (lon <= LONGITUDES[1]) & (np.abs(lat) <= RIGHT_ANGLE)))
    if not len(bad):
        return
    first = bad[0]
    mine = owner == owner[first]  # that obstacle's vertices: would they all be longitude and latitude swapped?
    swapped = bool(
        np.all((LONGITUDES[0] <= lat[mine]) & (lat[mine] <= LONGITUDES[1]) & (np.abs(lon[mine]) <= RIGHT_ANGLE))
    )
    hint = " (they read as longitude and latitude swapped: are the positions [latitude, longitude]?)" if swapped else ""
    raise InvalidValueError(
        f"{shown('obstacles')}: {names[owner[first]]} has the vertex {point_text(coordinates[first])}, which is not a "
        f"longitude and latitude (longitude {LONGITUDES[0]:g} to {LONGITUDES[1]:g}, latitude -90 to 90): on a "
        f"geographic raster every position is [longitude, latitude], GeoJSON's order (even with an EPSG:4326 crs "
        f"member){hint}"
    )


def _outside(geometry, bounds, region, surface, marked: bool = False) -> None:
    """Obstacles entirely outside the bounds: refused where they fall inside them read as WGS 84 longitude and
    latitude (the classic mistake on a projected raster, which a GeoJSON crs member marks), else a warning
    (``marked``: their CRS was said, by a crs member, so it is not asked about)."""
    import shapely

    frame = getattr(surface, "frame", None)
    crs = getattr(frame, "crs", None)
    lonlat = None if marked else from_lonlat(geometry, crs)
    if lonlat is not None and shapely.intersects(lonlat, region):
        assert crs is not None  # from_lonlat reads nothing without a CRS
        code = crs.to_epsg()
        raise InvalidValueError(
            f"{shown('obstacles')} lie entirely outside the bounds {tuple(bounds)} in the raster's CRS {crs.name!r}, "
            f"but inside them read as WGS 84 longitude and latitude: if that is what they are, say so, with "
            f"{LONLAT_CRS_MEMBER} in the GeoJSON (file or mapping), or transform shapely geometries with pyproj "
            f"into {f'EPSG:{code}' if code else 'the raster CRS'} first"
        )
    footprint = getattr(surface, "footprint", None)
    if frame is not None and frame.geographic and footprint is not None:
        # On a geographic raster the user's coordinates are lon/lat: its extent in them, not the plane's metres.
        lon0, lon1, lat0, lat1 = footprint
        where = (
            f"the raster's extent, longitude {number_text(lon0)} to {number_text(lon1)} and latitude "
            f"{number_text(lat0)} to {number_text(lat1)}"
        )
    else:
        where = f"the bounds {tuple(bounds)}"
    why = "" if marked else f" ({_which_crs(geometry, surface)})"
    held_warn(f"{shown('obstacles')} lie entirely outside {where}: they change nothing{why}")


def _which_crs(geometry, surface) -> str:
    """What to say of obstacles outside the bounds: in longitude and latitude on a projected raster, they are
    in the wrong CRS, most likely; else ask whether they are in the planner's."""
    import shapely

    frame = getattr(surface, "frame", None)
    crs = getattr(frame, "crs", None)
    xmin, ymin, xmax, ymax = shapely.bounds(geometry)
    if crs is not None and not crs.is_geographic and xmin >= -180 and xmax <= 180 and ymin >= -90 and ymax <= 90:
        return (
            f"they look like longitude and latitude, but the raster's CRS is {crs.name!r}: give them in it, "
            "reprojected with pyproj or shapely.ops.transform"
        )
    if crs is not None and crs.is_geographic:
        return f"are they in the raster's CRS, {crs.name!r}, as longitude and latitude?"
    return "are they in the planner's coordinates, the raster's CRS?"


def _passage_reach(bounds) -> float:
    """How far apart two polygons may be for their gap to count as a passage (wider ones are no constraint)."""
    xmin, xmax, ymin, ymax = bounds
    return _WIDE_PASSAGE * max(xmax - xmin, ymax - ymin)


def _mask(value: np.ndarray, surface) -> Obstacles:
    """A boolean mask of a raster's cells as obstacles."""
    if value.dtype != bool and value.ndim == 2 and value.shape[1] == 2:  # (n, 2) numbers: a polygon's vertices
        raise InvalidTypeError(
            f"{shown('obstacles')} as an array is a boolean mask of a raster's cells; an array of "
            f"shape {value.shape} of {value.dtype} looks like a polygon's vertices: give "
            "shapely.Polygon(vertices) (or a GeoJSON Polygon)"
        )
    if not callable(getattr(surface, "with_obstacle_cells", None)):
        raise InvalidTypeError(
            f"{shown('obstacles')} as an array is a mask of a raster's cells: plan on a RasterSurface, "
            "or give polygons or a rule inside(x, y)"
        )
    from scipy.ndimage import label

    masked = surface.with_obstacle_cells(value, "obstacles")
    if not value.any():
        raise InvalidValueError(f"{shown('obstacles')}: the mask marks no cell; give None for no obstacles")
    return Obstacles("mask", masked=masked, unmasked=surface, count=int(label(value)[1]))
