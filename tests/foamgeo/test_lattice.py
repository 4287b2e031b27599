"""Tests for foamgeo.lattice and foamgeo.unit_cells: exact topology and geometry facts."""

import doctest
import itertools
from collections import defaultdict

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree

import foamgeo.lattice
import foamgeo.unit_cells
from foamgeo.lattice import Lattice
from foamgeo.unit_cells import _voronoi_faces, cell_size_from_ppi, kelvin, weaire_phelan

BUILDERS = {"kelvin": kelvin, "weaire_phelan": weaire_phelan}
COUNTS = {"kelvin": (12, 24, 14, 2), "weaire_phelan": (46, 92, 54, 8)}  # V, E, F, C


def euler(lattice: Lattice) -> int:
    return len(lattice.nodes) - len(lattice.struts) + len(lattice.faces) - lattice.n_cells


def strut_keys(lattice: Lattice) -> set:
    """Struts as direction-free keys (i, j, shift) == (j, i, -shift)."""
    keys = set()
    for (i, j), s in zip(lattice.struts.tolist(), lattice.shifts.tolist(), strict=True):
        keys.add((i, j, tuple(s)))
        keys.add((j, i, tuple(-x for x in s)))
    return keys


def face_edges(lattice: Lattice):
    for cycle, offs in zip(lattice.faces, lattice.face_shifts, strict=True):
        for v in range(len(cycle)):
            w = (v + 1) % len(cycle)
            yield int(cycle[v]), int(cycle[w]), tuple((offs[w] - offs[v]).tolist())


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_counts_degree_and_euler(kind):
    lattice = BUILDERS[kind](1.0)
    assert (len(lattice.nodes), len(lattice.struts), len(lattice.faces), lattice.n_cells) == (
        COUNTS[kind]
    )
    assert np.all(lattice.node_degree == 4)
    assert euler(lattice) == 0
    assert np.all((lattice.nodes >= 0) & (lattice.nodes < lattice.box))


def test_weaire_phelan_faces_and_cell_volumes():
    wp = weaire_phelan()
    sizes = np.array([len(f) for f in wp.faces])
    assert sorted(np.unique(sizes, return_counts=True)[1].tolist()) == [6, 48]  # hex, pent
    cells = defaultdict(list)
    for a, _, _, polygon in _voronoi_faces("weaire_phelan"):
        cells[a].append(polygon)
    kinds = []
    for polygons in cells.values():
        volume = ConvexHull(np.concatenate(polygons)).volume * 1024
        n_pent = sum(len(p) == 5 for p in polygons)
        n_hex = sum(len(p) == 6 for p in polygons)
        kinds.append((round(volume, 9), n_pent, n_hex, len(polygons)))
    assert sorted(kinds) == [(125.0, 12, 0, 12)] * 2 + [(129.0, 12, 2, 14)] * 6


def test_kelvin_geometry():
    a = 2e-3
    k = kelvin(a)
    np.testing.assert_allclose(k.ligament_lengths, np.sqrt(2) / 4 * a, rtol=1e-14)
    sizes = [len(f) for f in k.faces]
    assert (sizes.count(4), sizes.count(6)) == (6, 8)
    expected = {
        tuple(np.mod(np.array(sign) * np.array(perm), 1.0).tolist())
        for perm in itertools.permutations((0.0, 0.25, 0.5))
        for sign in itertools.product((1, -1), repeat=3)
    }
    assert {tuple(p) for p in kelvin(1.0).nodes.tolist()} == expected
    np.testing.assert_allclose(k.nodes, kelvin(1.0).nodes * a, rtol=0, atol=1e-18)


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_faces_are_closed_strut_cycles(kind):
    lattice = BUILDERS[kind]()
    assert set(face_edges(lattice)) <= strut_keys(lattice)
    # Each strut is shared by exactly 3 faces in both foams (Plateau's rules).
    uses = defaultdict(int)
    for i, j, s in face_edges(lattice):
        key = min((i, j, s), (j, i, tuple(-x for x in s)))
        uses[key] += 1
    assert len(uses) == len(lattice.struts) and set(uses.values()) == {3}


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_tiling_joins_up(kind):
    unit = BUILDERS[kind](1.5)
    counts = (2, 3, 1)
    tiled = unit.tiled(*counts)
    n_tiles = 6
    v, e, f, c = COUNTS[kind]
    assert (len(tiled.nodes), len(tiled.struts), len(tiled.faces), tiled.n_cells) == (
        v * n_tiles,
        e * n_tiles,
        f * n_tiles,
        c * n_tiles,
    )
    np.testing.assert_array_equal(tiled.box, unit.box * counts)
    assert np.all(tiled.node_degree == 4)
    assert euler(tiled) == 0
    # No duplicate nodes, measured with periodic distances on the new torus.
    distances, _ = cKDTree(tiled.nodes, boxsize=tiled.box).query(tiled.nodes, k=2)
    assert distances[:, 1].min() > 0.1 * unit.ligament_lengths.min()
    # Every tiled strut is a unit strut moved by a tile: same vector, hence same length.
    vectors = tiled.strut_vectors.reshape(n_tiles, e, 3)
    np.testing.assert_allclose(
        vectors, np.broadcast_to(unit.strut_vectors, vectors.shape), rtol=0, atol=1e-12
    )
    assert set(face_edges(tiled)) <= strut_keys(tiled)


def test_tiling_twice_equals_tiling_once_in_counts_and_lengths():
    wp = weaire_phelan()
    twice = wp.tiled(2, 1, 1).tiled(1, 2, 1)
    once = wp.tiled(2, 2, 1)
    assert len(twice.struts) == len(once.struts)
    np.testing.assert_allclose(np.sort(twice.ligament_lengths), np.sort(once.ligament_lengths))
    assert np.all(twice.node_degree == 4)


def test_scaled_and_mean_ligament_length():
    wp = weaire_phelan(1.0)
    big = wp.scaled(3.0)
    np.testing.assert_array_equal(big.nodes, wp.nodes * 3.0)
    np.testing.assert_array_equal(big.box, wp.box * 3.0)
    np.testing.assert_array_equal(big.struts, wp.struts)
    assert big.mean_ligament_length == pytest.approx(3.0 * wp.mean_ligament_length, rel=1e-15)
    sized = wp.with_mean_ligament_length(0.707e-3)
    assert sized.mean_ligament_length == pytest.approx(0.707e-3, rel=1e-14)
    assert wp.box.tolist() == [1.0, 1.0, 1.0]  # the original is untouched


def test_arrays_are_read_only_copies():
    source = np.array([[0.0, 0.5, 0.5]])
    ring = Lattice(source, np.array([[0, 0]]), np.array([[1, 0, 0]]), np.ones(3))
    source[0, 0] = 0.9
    assert ring.nodes[0, 0] == 0.0
    with pytest.raises(ValueError):
        ring.nodes[0, 0] = 1.0
    assert ring.node_degree.tolist() == [2]


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_unwrapped_segments_are_struts(kind):
    lattice = BUILDERS[kind](1e-3)
    points, segments = lattice.unwrapped()
    assert points.dtype == np.float64 and segments.dtype == np.int64
    assert segments.shape == lattice.struts.shape
    lengths = np.linalg.norm(points[segments[:, 1]] - points[segments[:, 0]], axis=1)
    np.testing.assert_allclose(lengths, lattice.ligament_lengths, rtol=1e-14)
    np.testing.assert_array_equal(points[: len(lattice.nodes)], lattice.nodes)
    assert len(np.unique(points, axis=0)) == len(points)


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_arrays_round_trip(kind, tmp_path):
    lattice = BUILDERS[kind](0.7e-3).tiled(1, 2, 1)
    arrays = lattice.as_arrays()
    np.savez(tmp_path / "lattice.npz", **arrays)
    with np.load(tmp_path / "lattice.npz") as loaded:
        back = Lattice.from_arrays(dict(loaded))
    for name in ("nodes", "struts", "shifts", "box"):
        np.testing.assert_array_equal(getattr(back, name), getattr(lattice, name))
        assert getattr(back, name).dtype == getattr(lattice, name).dtype
    assert back.periodic is True and back.n_cells == lattice.n_cells
    assert len(back.faces) == len(lattice.faces)
    ours, theirs = back.faces + back.face_shifts, lattice.faces + lattice.face_shifts
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_ppi_relation():
    # Kelvin face area per period, side 1: 6 squares (1/8) + 8 hexagons (3 sqrt(3) / 16).
    area = 0.75 + 1.5 * np.sqrt(3)
    assert cell_size_from_ppi(40, kind="kelvin") == pytest.approx(area * 25.4e-3 / 80, rel=1e-12)
    # The relation is a nominal 1/ppi law: 20 vs 40 PPI ligaments differ by exactly 2.
    ratio = cell_size_from_ppi(20) / cell_size_from_ppi(40)
    assert ratio == pytest.approx(2.0, rel=1e-15)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: kelvin(-1.0), r"cell_size must be > 0.*-1\.0"),
        (lambda: weaire_phelan(0.0), r"cell_size must be > 0.*0\.0"),
        (lambda: weaire_phelan(float("nan")), r"cell_size.*nan"),
        (lambda: kelvin().tiled(0, 1, 1), r"nx must be >= 1, got 0"),
        (lambda: kelvin().tiled(1, -2, 1), r"ny must be >= 1, got -2"),
        (lambda: kelvin().tiled(1, 1, 1.5), r"nz must be a positive integer, got 1\.5"),
        (lambda: kelvin().tiled(True, 1, 1), r"nx must be a positive integer, got True"),
        (lambda: kelvin().scaled(-2.0), r"factor must be > 0.*-2\.0"),
        (lambda: kelvin().with_mean_ligament_length(0), r"length must be > 0.*0"),
        (lambda: cell_size_from_ppi(0), r"ppi must be > 0.*0"),
        (lambda: cell_size_from_ppi(20, kind="octet"), r"kind must be one of.*'octet'"),
        (
            lambda: Lattice(np.zeros((2, 2)), np.zeros((0, 2)), np.zeros((0, 3)), np.ones(3)),
            r"nodes must have shape \(n, 3\), got \(2, 2\)",
        ),
        (
            lambda: Lattice(np.zeros((1, 3)), np.zeros((0, 2)), np.zeros((0, 3)), -np.ones(3)),
            r"box must be 3 finite values > 0",
        ),
        (
            lambda: Lattice(np.zeros((1, 3)), np.array([[0, 1]]), np.zeros((1, 3)), np.ones(3)),
            r"struts must index nodes",
        ),
        (
            lambda: Lattice(
                np.zeros((1, 3)),
                np.array([[0, 0]]),
                np.array([[1, 0, 0]]),
                np.ones(3),
                periodic=False,
            ),
            r"shifts must be all zero",
        ),
        (
            lambda: Lattice(
                np.zeros((1, 3)), np.zeros((0, 2)), np.zeros((0, 3)), np.ones(3), periodic=False
            ).tiled(2, 1, 1),
            r"tiled needs a periodic lattice, got periodic=False",
        ),
    ],
)
def test_bad_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize("module", [foamgeo.lattice, foamgeo.unit_cells])
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
