"""Graph building at scale: the chunked, sort-based k-NN, radius and lattice pairs, the CSR laid out without a
lexsort, a query's copy of it, the chunked weighing and its progress reports, all equal to the straightforward
code they replace (kept here as the reference), and the memory estimate that admits 10^6 k-NN samples."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

import rmdijkstra
from rmdijkstra.budget import DEFAULT_MEMORY_BUDGET, GRAPH_BYTES_PER_EDGE, KNN_EDGE_SHARE, roadmap_bytes
from rmdijkstra.costs import ChordCost, SurfaceLengthCost
from rmdijkstra.limits import as_slope_limit
from rmdijkstra.roadmap import build_roadmap, graphs
from rmdijkstra.roadmap import roadmap as roadmap_module
from rmdijkstra.roadmap.graphs import (
    KNN_STAGE,
    knn_pairs,
    lattice_pairs,
    prm_k,
    radius_pairs,
    symmetric_graph,
    symmetric_layout,
)
from rmdijkstra.roadmap.roadmap import WEIGH_STAGE, Connections, weigh_pairs

BOUNDS = (-1.0, 11.0, -1.0, 11.0)


# ---------------------------------------------------------------- the reference: the code before chunking


def reference_knn_pairs(nodes, k):
    """Every node's k nearest in one query, edges deduped by np.unique: (i, j, kth)."""
    n = len(nodes)
    neighbours = np.asarray(cKDTree(nodes).query(nodes, k=k + 1)[1]).reshape(n, k + 1)
    rows = np.repeat(np.arange(n), k + 1)
    cols = neighbours.reshape(-1)
    keep = rows != cols
    i, j = np.minimum(rows, cols)[keep], np.maximum(rows, cols)[keep]
    key = np.unique(i.astype(np.int64) * n + j)
    return (key // n).astype(np.int32), (key % n).astype(np.int32), neighbours[:, -1]


def reference_radius_pairs(nodes, radius):
    pairs = cKDTree(nodes).query_pairs(radius, output_type="ndarray").astype(np.int64)
    n = len(nodes)
    key = np.unique(pairs.min(axis=1) * n + pairs.max(axis=1))
    return (key // n).astype(np.int32), (key % n).astype(np.int32)


def reference_lattice_pairs(shape, stencil):
    nx, ny = (shape, shape) if np.ndim(shape) == 0 else shape
    iy, ix = np.divmod(np.arange(nx * ny), nx)
    heads, tails = [], []
    for dx, dy in graphs.STENCILS[stencil]:
        ok = (ix + dx >= 0) & (ix + dx < nx) & (iy + dy >= 0) & (iy + dy < ny)
        heads.append(np.flatnonzero(ok))
        tails.append((iy[ok] + dy) * nx + ix[ok] + dx)
    i, j = np.concatenate(heads), np.concatenate(tails)
    n = nx * ny
    key = np.unique(np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j))
    return (key // n).astype(np.int32), (key % n).astype(np.int32)


def reference_symmetric_graph(n, i, j, weights, reverse=None):
    rows, cols = np.concatenate([i, j]), np.concatenate([j, i])
    data = np.concatenate([weights, weights if reverse is None else reverse])
    passable = np.isfinite(data)
    rows, cols, data = rows[passable], cols[passable], data[passable]
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return sp.csr_array((data[order], cols.astype(np.int32), indptr), shape=(n, n))


def reference_with_points(adjacency, n, m, connections, direct=()):
    """The joined graph from its definition, densely and one edge at a time (no code shared with
    ``Roadmap.with_points``): the roadmap's entries; each connection (point p, node v) weighed ``weight``
    from v to the point's node n + p and ``reverse`` (else ``weight``) back; each direct edge (p, q, w[, r])
    w from n + p to n + q and r (else w) back; an infinite weight leaves its direction out.

    Returns
    -------
    stored : (n + m, n + m) bool
        Which entries the graph holds (a zero weight is an entry).
    value : (n + m, n + m) float
        Their weights (0 where none).
    """
    size = n + m
    stored, value = np.zeros((size, size), bool), np.zeros((size, size))

    def join(row, col, weight):
        if np.isfinite(weight):
            assert not stored[row, col], f"the edge {row} -> {col} is given twice"
            stored[row, col], value[row, col] = True, weight

    roadmap = adjacency.tocoo()
    for row, col, weight in zip(roadmap.row, roadmap.col, roadmap.data):
        join(int(row), int(col), float(weight))
    backward = connections.weight if connections.reverse is None else connections.reverse
    for point, node, there, back in zip(connections.point, connections.node, connections.weight, backward):
        join(int(node), n + int(point), float(there))
        join(n + int(point), int(node), float(back))
    for edge in direct:
        p, q, there, back = edge[0], edge[1], edge[2], edge[-1]
        join(n + p, n + q, float(there))
        join(n + q, n + p, float(back))
    return stored, value


def assert_same_graph(graph, reference):
    """A canonical CSR of exactly the reference's entries (:func:`reference_with_points`): each row's columns
    strictly rising (sorted, no duplicates), every weight bit for bit, int32 indices."""
    stored, value = reference
    assert graph.shape == stored.shape
    assert graph.indices.dtype == graph.indptr.dtype == np.int32
    rows = np.repeat(np.arange(graph.shape[0]), np.diff(graph.indptr))
    rising = np.diff(graph.indices) > 0
    assert np.all(rising | (rows[1:] != rows[:-1]))
    assert graph.nnz == stored.sum()
    assert stored[rows, graph.indices].all()
    np.testing.assert_array_equal(graph.data, value[rows, graph.indices])


def assert_same_csr(graph, reference):
    """The same entries in the same order (values; the index dtype is int32 wherever it fits)."""
    assert graph.shape == reference.shape
    np.testing.assert_array_equal(graph.indptr, reference.indptr)
    np.testing.assert_array_equal(graph.indices, reference.indices)
    np.testing.assert_array_equal(graph.data, reference.data)
    assert graph.indices.dtype == graph.indptr.dtype == np.int32
    assert graph.has_sorted_indices


def assert_same_pairs(pairs, reference):
    for got, expected in zip(pairs, reference):
        np.testing.assert_array_equal(got, expected)
    assert pairs[0].dtype == pairs[1].dtype == np.int32


@pytest.fixture
def small_chunks(monkeypatch):
    """Chunks of a few items, so that every chunk boundary is crossed many times."""
    monkeypatch.setattr(graphs, "KNN_QUERY_CHUNK", 7)
    monkeypatch.setattr(graphs, "_CHECK_CHUNK", 5)
    monkeypatch.setattr(roadmap_module, "WEIGH_CHUNK", 11)


def random_points(n, seed, duplicates=0):
    """n points uniform in the paper's workspace, the last ``duplicates`` of them copies of earlier ones."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1, 11, (n, 2))
    if duplicates:
        points[n - duplicates :] = points[rng.integers(0, n - duplicates, duplicates)]
    return points


# ---------------------------------------------------------------- k-NN, radius and lattice pairs


def test_knn_pairs_by_hand_with_its_kth():
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [7.0, 0.0]])
    i, j, kth = knn_pairs(nodes, 2, return_kth=True)
    # 2 nearest: 0 -> 1, 2; 1 -> 0, 2; 2 -> 1, 0; 3 -> 2, 1.
    assert list(zip(i.tolist(), j.tolist())) == [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3)]
    assert kth.tolist() == [2, 2, 0, 1]


@pytest.mark.parametrize("n, k", [(1, 0), (2, 0), (2, 1), (3, 2), (5, 4), (40, 39), (40, 1), (300, 12), (300, 299)])
@pytest.mark.parametrize("duplicates", [0, 3])
def test_knn_pairs_equal_the_reference(small_chunks, n, k, duplicates):
    nodes = random_points(n, seed=n + k, duplicates=min(duplicates, n - 1))
    *pairs, kth = knn_pairs(nodes, k, return_kth=True)
    *expected, expected_kth = reference_knn_pairs(nodes, k)
    assert_same_pairs(pairs, expected)
    np.testing.assert_array_equal(kth, expected_kth)
    assert_same_pairs(knn_pairs(nodes, k, tree=cKDTree(nodes)), expected)  # a tree given, no kth


def test_knn_pairs_of_many_coincident_points(small_chunks):
    # 30 copies of one point among others: the k-d tree reorders coincident points, and a node's own id may
    # drop out of its k + 1 nearest.
    nodes = np.vstack([np.zeros((30, 2)), random_points(50, seed=1), np.ones((10, 2))])
    for k in (1, 5, 29, 40, 89):
        *pairs, kth = knn_pairs(nodes, k, return_kth=True)
        *expected, expected_kth = reference_knn_pairs(nodes, k)
        assert_same_pairs(pairs, expected)
        np.testing.assert_array_equal(kth, expected_kth)


@settings(max_examples=60)
@given(
    cells=st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=2, max_size=60),
    k=st.integers(0, 59),
    chunk=st.integers(1, 9),
)
def test_knn_pairs_on_a_small_grid_equal_the_reference(cells, k, chunk):
    """Points on a 7 x 7 grid: many equal distances and coincident points, where ties decide."""
    nodes = np.asarray(cells, dtype=float)
    k = min(k, len(nodes) - 1)
    saved = graphs.KNN_QUERY_CHUNK
    graphs.KNN_QUERY_CHUNK = chunk
    try:
        *pairs, kth = knn_pairs(nodes, k, return_kth=True)
    finally:
        graphs.KNN_QUERY_CHUNK = saved
    *expected, expected_kth = reference_knn_pairs(nodes, k)
    assert_same_pairs(pairs, expected)
    np.testing.assert_array_equal(kth, expected_kth)


def test_knn_pairs_at_prm_k_on_many_samples(monkeypatch):
    # Many samples in many k-d tree query chunks, the last one partial: 4,000 nodes in chunks of 512 (eight, as
    # 20,000 in the default 4,096 were five), so the reference's k-NN query is a fifth of the time.
    monkeypatch.setattr(graphs, "KNN_QUERY_CHUNK", 1 << 9)
    nodes = random_points(4000, seed=3)
    assert len(nodes) % graphs.KNN_QUERY_CHUNK and len(nodes) // graphs.KNN_QUERY_CHUNK >= 5
    k = prm_k(len(nodes) + 2)
    *pairs, kth = knn_pairs(nodes, k, return_kth=True)
    *expected, expected_kth = reference_knn_pairs(nodes, k)
    assert_same_pairs(pairs, expected)
    np.testing.assert_array_equal(kth, expected_kth)
    # Each edge once, i < j, sorted: the contract symmetric_graph's fast path relies on.
    i, j = pairs
    assert np.all(i < j) and np.all(np.diff(i.astype(np.int64) * len(nodes) + j) > 0)


@pytest.mark.parametrize("radius", [0.0, 0.3, 1.0, 20.0])
def test_radius_pairs_equal_the_reference(radius):
    nodes = random_points(400, seed=4, duplicates=5)
    assert_same_pairs(radius_pairs(nodes, radius), reference_radius_pairs(nodes, radius))


def test_radius_pairs_on_a_grid_at_exactly_the_spacing():
    nodes = graphs.lattice_points((0, 9, 0, 9), 10)
    assert_same_pairs(radius_pairs(nodes, 1.0), reference_radius_pairs(nodes, 1.0))


@pytest.mark.parametrize("shape", [1, 2, 9, (1, 5), (5, 1), (7, 3), (2, 11)])
@pytest.mark.parametrize("stencil", [8, 16, 32])
def test_lattice_pairs_equal_the_reference(shape, stencil):
    assert_same_pairs(lattice_pairs(shape, stencil), reference_lattice_pairs(shape, stencil))


# ---------------------------------------------------------------- the symmetric CSR


def _weights(count, seed, *, zeros=0, infinite=0.0):
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0.1, 2.0, count)
    weights[:zeros] = 0.0  # coincident nodes: explicit zero entries
    weights[rng.random(count) < infinite] = np.inf
    return weights


@pytest.mark.parametrize("infinite", [0.0, 0.1, 1.0])
@pytest.mark.parametrize("directed", [False, True])
def test_symmetric_graph_of_sorted_pairs_equals_the_reference(small_chunks, infinite, directed):
    nodes = random_points(500, seed=5, duplicates=4)
    i, j = knn_pairs(nodes, 9)
    weights = _weights(len(i), 6, zeros=3, infinite=infinite)
    reverse = _weights(len(i), 7, zeros=2, infinite=infinite) if directed else None
    graph = symmetric_graph(len(nodes) + 3, i, j, weights, reverse)  # three isolated nodes at the end
    assert_same_csr(graph, reference_symmetric_graph(len(nodes) + 3, i, j, weights, reverse))
    assert graph.nnz == np.isfinite(weights).sum() + np.isfinite(weights if reverse is None else reverse).sum()


def test_symmetric_graph_keeps_zero_weights_as_entries():
    graph = symmetric_graph(3, np.array([0, 1], np.int32), np.array([1, 2], np.int32), np.array([0.0, 2.0]))
    assert graph.nnz == 4 and graph.indices.tolist() == [1, 0, 2, 1] and graph.data.tolist() == [0.0, 0.0, 2.0, 2.0]


@pytest.mark.parametrize("case", ["shuffled", "reversed ends", "repeated pair", "self loop", "int64 ids"])
def test_symmetric_graph_of_other_pairs_equals_the_reference(small_chunks, case):
    rng = np.random.default_rng(8)
    nodes = random_points(200, seed=9)
    i, j = knn_pairs(nodes, 6)
    weights, reverse = _weights(len(i), 10, infinite=0.05), _weights(len(i), 11, infinite=0.05)
    if case == "shuffled":
        order = rng.permutation(len(i))
        i, j, weights, reverse = i[order], j[order], weights[order], reverse[order]
    elif case == "reversed ends":
        flip = rng.random(len(i)) < 0.3
        i, j = np.where(flip, j, i), np.where(flip, i, j)
    elif case == "repeated pair":
        i, j, weights, reverse = (np.insert(a, 5, a[5]) for a in (i, j, weights, reverse + 1.0))
    elif case == "self loop":
        i, j = np.insert(i, 0, 0), np.insert(j, 0, 0)
        weights, reverse = np.insert(weights, 0, 0.5), np.insert(reverse, 0, 0.7)
    else:
        i, j = i.astype(np.int64), j.astype(np.int64)
    for back in (None, reverse):
        assert_same_csr(
            symmetric_graph(len(nodes), i, j, weights, back), reference_symmetric_graph(len(nodes), i, j, weights, back)
        )


def test_symmetric_graph_of_no_edges():
    empty = np.empty(0, np.int32)
    for n in (0, 4):
        graph = symmetric_graph(n, empty, empty, np.empty(0))
        assert graph.shape == (n, n) and graph.nnz == 0 and graph.indptr.tolist() == [0] * (n + 1)


@settings(max_examples=60)
@given(n=st.integers(1, 12), data=st.data())
def test_symmetric_graph_equals_the_reference_on_any_sorted_pairs(n, data):
    pairs = sorted(
        {
            tuple(sorted(p))
            for p in data.draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=40))
            if p[0] != p[1]
        }
    )
    i = np.array([p[0] for p in pairs], np.int32)
    j = np.array([p[1] for p in pairs], np.int32)
    values = st.sampled_from([0.0, 0.5, 1.0, 2.5, np.inf])
    weights = np.array(data.draw(st.lists(values, min_size=len(i), max_size=len(i))), float)
    reverse = np.array(data.draw(st.lists(values, min_size=len(i), max_size=len(i))), float)
    for back in (None, reverse):
        assert_same_csr(symmetric_graph(n, i, j, weights, back), reference_symmetric_graph(n, i, j, weights, back))


def test_symmetric_layout_is_for_sorted_pairs_only_and_makes_one_graph():
    i, j = np.array([0, 0, 1], np.int32), np.array([1, 2, 2], np.int32)
    assert symmetric_layout(3, j, i) is None and symmetric_layout(3, i[::-1], j[::-1]) is None
    layout = symmetric_layout(3, i, j)
    assert layout.indices.tolist() == [1, 2, 0, 2, 0, 1] and layout.upper.tolist() == [1, 1, 0, 1, 0, 0]
    # 0 -> 1 weighs 1 and back 4; 0 -> 2 weighs 2, closed back; 1 -> 2 is closed, back weighs 6.
    graph = layout.graph(np.array([1.0, 2.0, np.inf]), np.array([4.0, np.inf, 6.0]))
    assert graph.indptr.tolist() == [0, 2, 3, 4] and graph.indices.tolist() == [1, 2, 0, 1]
    assert graph.data.tolist() == [1.0, 2.0, 4.0, 6.0]
    assert_same_csr(
        graph, reference_symmetric_graph(3, i, j, np.array([1.0, 2.0, np.inf]), np.array([4.0, np.inf, 6.0]))
    )
    with pytest.raises(RuntimeError, match="one graph only"):
        layout.graph(np.ones(3))


def test_a_weighing_that_fails_fails_the_build_beside_its_layout():
    """The layout's thread is waited for and the weighing's error raised, as without it."""

    class Failing:
        def height(self, x, y):
            return np.zeros(np.shape(x))

        def gradient(self, x, y):
            raise rmdijkstra.SurfaceError("no gradient here")

    with pytest.raises(rmdijkstra.SurfaceError, match="no gradient here"):
        build_roadmap(random_points(300, seed=19), "knn", SurfaceLengthCost(Failing(), 16), k=8)


# ---------------------------------------------------------------- a query's copy of the roadmap


@pytest.fixture(scope="module")
def knn_roadmap():
    surface = rmdijkstra.scenario("one-peak").surface
    return build_roadmap(
        random_points(2000, seed=12, duplicates=3), "knn", SurfaceLengthCost(surface, 16), k=prm_k(2002)
    )


@pytest.mark.parametrize("count", [1, 2, 50])
def test_with_points_equals_the_reference(knn_roadmap, count):
    points = random_points(count, seed=13 + count)
    connections = knn_roadmap.connect(points)
    direct = [(0, count - 1, 3.0, 4.0)] if count > 1 else []
    graph = knn_roadmap.with_points(count, connections, direct)
    n = len(knn_roadmap.nodes)
    assert_same_graph(graph, reference_with_points(knn_roadmap.adjacency, n, count, connections, direct))


def test_with_points_leaves_out_infinite_directions(knn_roadmap):
    n = len(knn_roadmap.nodes)
    points = random_points(5, seed=14)
    joined = knn_roadmap.connect(points)
    rng = np.random.default_rng(15)
    weight, reverse = joined.weight.copy(), joined.weight * 1.5
    weight[rng.random(len(weight)) < 0.3] = np.inf  # closed from the node to the point
    reverse[rng.random(len(reverse)) < 0.3] = np.inf  # closed from the point to the node
    connections = Connections(joined.point, joined.node, weight, reverse)
    direct = [(0, 1, np.inf, 2.0), (2, 3, 1.0, np.inf), (1, 4, 0.0, 0.0)]
    graph = knn_roadmap.with_points(5, connections, direct)
    assert_same_graph(graph, reference_with_points(knn_roadmap.adjacency, n, 5, connections, direct))
    # The roadmap itself is unchanged.
    assert knn_roadmap.adjacency.shape == (n, n)


def test_with_points_joined_to_no_node(knn_roadmap):
    n = len(knn_roadmap.nodes)
    none = np.empty(0, np.intp)
    connections = Connections(none, none, np.empty(0))
    graph = knn_roadmap.with_points(2, connections, [(0, 1, 1.0, 1.0)])
    assert_same_graph(graph, reference_with_points(knn_roadmap.adjacency, n, 2, connections, [(0, 1, 1.0, 1.0)]))


def test_a_querys_knn_graph_is_every_edge_the_rule_joins_weighed_by_the_cost_both_ways():
    """From the definition, with no roadmap code: a query point joins the nodes among its k nearest and the nodes
    that would take it among their k nearest (no farther than their own k-th neighbour), each edge weighed by
    the surface length from the node to the point and back; the roadmap's own edges are kept as they are."""
    nodes, points, k = random_points(40, seed=21), random_points(3, seed=22), 4
    cost = SurfaceLengthCost(rmdijkstra.scenario("one-peak").surface, 16)
    roadmap = build_roadmap(nodes, "knn", cost, k=k)
    graph = roadmap.with_points(len(points), roadmap.connect(points))
    n = len(nodes)
    among_nodes = np.hypot(*(nodes[:, None, :] - nodes[None, :, :]).transpose(2, 0, 1))
    kth = np.sort(among_nodes, axis=1)[:, k]  # (column 0 is the node itself)
    to_points = np.hypot(*(points[:, None, :] - nodes[None, :, :]).transpose(2, 0, 1))  # (m, n)
    nearest = np.argsort(to_points, axis=1)[:, :k]
    dense = graph.toarray()
    for p in range(len(points)):
        joined = set(nearest[p].tolist()) | set(np.flatnonzero(to_points[p] <= kth).tolist())
        for v in range(n):
            there = cost.weigh(nodes[v][None], points[p][None])[0]
            back = cost.weigh(points[p][None], nodes[v][None])[0]
            expected = (there, back) if v in joined else (0.0, 0.0)
            assert (dense[v, n + p], dense[n + p, v]) == pytest.approx(expected, rel=1e-13), (p, v)
    assert not dense[n:, n:].any()  # no direct edges were asked for
    np.testing.assert_array_equal(dense[:n, :n], roadmap.adjacency.toarray())


# ---------------------------------------------------------------- the chunked weighing and its progress


@pytest.mark.parametrize("cost", ["surface length", "adaptive", "chord", "slope limit"])
def test_weigh_pairs_in_chunks_equals_one_call(small_chunks, cost):
    scenario = rmdijkstra.scenario("one-peak")
    surface = scenario.surface
    if cost == "slope limit":  # climbs and descents limited differently: a directed graph
        limit = as_slope_limit(max_uphill=20, max_downhill=30).checked_in(BOUNDS)
        weigher = SurfaceLengthCost(surface, 16, slope_limit=limit)
    elif cost == "chord":
        weigher = ChordCost(surface)
    else:
        weigher = SurfaceLengthCost(surface, "adaptive" if cost == "adaptive" else 16)
    nodes = random_points(300, seed=16)
    i, j = knn_pairs(nodes, 8)
    weights, reverse = weigh_pairs(weigher, nodes, i, j)
    there, back = weigher.weigh_both(nodes[i], nodes[j])
    np.testing.assert_array_equal(weights, there)
    np.testing.assert_array_equal(reverse, back if weigher.directed else there)
    assert (reverse is weights) == (not weigher.directed)


class Recorder:
    """A progress callback that keeps every call."""

    def __init__(self):
        self.calls = []

    def __call__(self, stage, done, total):
        self.calls.append((stage, done, total))

    def stages(self):
        return list(dict.fromkeys(stage for stage, _, _ in self.calls))

    def of(self, stage):
        return [(done, total) for name, done, total in self.calls if name == stage]


def _assert_counts_up_to(calls, total):
    done = [d for d, _ in calls]
    assert len(calls) > 1 and all(t == total for _, t in calls)
    assert done == sorted(done) and done[-1] == total and done[0] > 0


def test_progress_of_a_knn_roadmap(small_chunks):
    surface = rmdijkstra.scenario("one-peak").surface
    nodes = random_points(100, seed=17)
    progress = Recorder()
    roadmap = build_roadmap(nodes, "knn", SurfaceLengthCost(surface, 16), k=6, progress=progress)
    assert progress.stages() == [KNN_STAGE, WEIGH_STAGE] == ["k-NN query", "weighing edges"]
    _assert_counts_up_to(progress.of(KNN_STAGE), len(nodes))  # nodes queried
    _assert_counts_up_to(progress.of(WEIGH_STAGE), roadmap.edges)  # edges weighed
    assert len(progress.of(KNN_STAGE)) == -(-len(nodes) // graphs.KNN_QUERY_CHUNK)
    # The same roadmap as without progress, which makes no calls at all.
    plain = build_roadmap(nodes, "knn", SurfaceLengthCost(surface, 16), k=6)
    assert_same_csr(roadmap.adjacency, plain.adjacency)


@pytest.mark.parametrize(
    "graph, options",
    [("radius", {"radius": 1.5}), ("complete", {}), ("lattice", {"resolution": 12, "stencil": 16, "bounds": BOUNDS})],
)
def test_progress_of_other_roadmaps_is_the_weighing(small_chunks, graph, options):
    surface = rmdijkstra.scenario("one-peak").surface
    nodes = graphs.lattice_points(BOUNDS, 12) if graph == "lattice" else random_points(60, seed=18)
    progress = Recorder()
    roadmap = build_roadmap(nodes, graph, SurfaceLengthCost(surface, 16), progress=progress, **options)
    assert progress.stages() == [WEIGH_STAGE]
    _assert_counts_up_to(progress.of(WEIGH_STAGE), roadmap.edges)


def test_a_chunked_roadmap_plans_the_same_path(monkeypatch):
    """Chunk sizes change nothing a plan returns (weights, path, length), to the last bit."""
    scenario = rmdijkstra.scenario("one-peak")
    before = scenario.plan("rm-dijkstra", graph="knn", samples=800, rng=0)
    monkeypatch.setattr(graphs, "KNN_QUERY_CHUNK", 13)
    monkeypatch.setattr(roadmap_module, "WEIGH_CHUNK", 1000)
    after = scenario.plan("rm-dijkstra", graph="knn", samples=800, rng=0)
    assert after.length == before.length and after.graph_cost == before.graph_cost
    np.testing.assert_array_equal(after.path_nodes, before.path_nodes)


# ---------------------------------------------------------------- the memory estimate


def test_the_default_budget_admits_a_knn_graph_of_a_million_samples():
    count = 10**6
    k = prm_k(count + 2)
    need = roadmap_bytes("knn", count, k=k)
    assert need <= DEFAULT_MEMORY_BUDGET
    # Measured with benchmarks/bench_batch.py: 30.2 M edges, 1.55 GiB above the interpreter; the estimate
    # counts more edges than that and at least the bytes a stored edge and its query's copy take (2 x 24).
    assert KNN_EDGE_SHARE * count * k > 30.2e6 and need > 1.55 * 2**30
    assert GRAPH_BYTES_PER_EDGE["knn"] >= 24
    # Twice the samples are refused, before any work.
    with pytest.raises(rmdijkstra.GraphTooLargeError, match="knn graph on 2,000,000 nodes"):
        rmdijkstra.scenario("one-peak").planner("rm-dijkstra", graph="knn", samples=2 * count, rng=0)


def test_a_users_points_are_estimated_at_the_k_nn_bound_since_they_need_not_pair_up():
    """Points on a line whose gaps double: every node's neighbours lie below it, and few take it back, so
    the graph holds nearly its bound N k edges; the estimate for a user's points counts the bound."""
    count, k = 60, 5
    points = np.column_stack([np.cumsum(2.0 ** np.arange(count, dtype=float)), np.zeros(count)])
    edges = len(knn_pairs(points, k)[0])
    assert edges == 285 > KNN_EDGE_SHARE * count * k  # 95 % of the bound, past the samplers' share
    bounds = (0.0, points[-1, 0], -1.0, 1.0)
    planner = rmdijkstra.Planner("0 * x", bounds=bounds, graph="knn", k=k, points=points)
    assert planner._held == roadmap_bytes("knn", count, k=k, knn_share=1.0)
    sampled = rmdijkstra.Planner("0 * x", bounds=bounds, graph="knn", k=k, samples=count, rng=0)
    assert sampled._held == roadmap_bytes("knn", count, k=k) < planner._held


@pytest.mark.parametrize("origin, extent", [((5e5, 5e6), 1000.0), ((5e5, 5e6), 1e-2), ((0.0, 0.0), 1e-3)])
def test_knn_pairs_equal_the_reference_at_utm_sized_and_tiny_scales(small_chunks, origin, extent):
    """Where coordinates are 10^6 times the gaps between points (1 cm at UTM-sized coordinates), the pairs that
    choose each other are still told apart from the rest exactly: the same edges as the reference."""
    rng = np.random.default_rng(1)
    points = np.asarray(origin) + rng.uniform(0.0, extent, (3000, 2))
    points = np.vstack([points, points[:50]])  # coincident points too
    for got, expected in zip(knn_pairs(points, 20), reference_knn_pairs(points, 20)):
        np.testing.assert_array_equal(got, expected)
