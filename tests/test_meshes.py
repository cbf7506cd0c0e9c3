"""load_meshes and the bundled meshes (size, credit, fidelity to the full YCB meshes)."""

from importlib import resources
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
from _shared import DATA, YCB
from scipy.spatial import cKDTree

from skslice import render_view, viewpoint_grid
from skslice.datasets import BENCHMARK_OBJECTS, BUNDLED_MESHES, load_meshes


def shared_data() -> Path:
    """Return the shared data folder with its YCB meshes; skipped when absent."""
    if not YCB.is_dir():
        pytest.skip(f"shared data not found at {DATA}")
    return DATA


def bundled_folder() -> Path:
    return Path(str(resources.files("skslice.datasets") / "data" / "meshes"))


def test_bundled_set():
    meshes = load_meshes()
    assert tuple(meshes) == BUNDLED_MESHES
    assert len(meshes) == 25
    for name, mesh in meshes.items():
        assert isinstance(mesh, o3d.geometry.TriangleMesh)
        assert 3000 <= len(mesh.triangles) <= 5000, name
        extent = mesh.get_axis_aligned_bounding_box().get_extent()
        assert 0.02 < extent.max() < 0.3, name  # metres
        # no holes: every edge is shared by two triangles (rays would leak through a hole)
        assert len(mesh.get_non_manifold_edges(allow_boundary_edges=False)) == 0, name


def test_the_benchmark_objects_are_ten_bundled_meshes():
    # the objects behind the library benchmarks' published figures
    assert BENCHMARK_OBJECTS == (
        "003_cracker_box",
        "004_sugar_box",
        "005_tomato_soup_can",
        "006_mustard_bottle",
        "008_pudding_box",
        "009_gelatin_box",
        "025_mug",
        "036_wood_block",
        "071_nine_hole_peg_test",
        "077_rubiks_cube",
    )
    assert set(BENCHMARK_OBJECTS) <= set(BUNDLED_MESHES)
    assert list(load_meshes(BENCHMARK_OBJECTS)) == list(BENCHMARK_OBJECTS)


def test_bundled_data_size_and_credit():
    data = bundled_folder().parent
    total = sum(p.stat().st_size for p in data.rglob("*") if p.is_file())
    assert total < 5e6, f"bundled data hold {total / 1e6:.2f} MB"
    credits = (bundled_folder() / "CREDITS.md").read_text()
    assert "CC BY 4.0" in credits
    assert "Calli" in credits
    assert "Yale-CMU-Berkeley" in credits
    stems = sorted(p.stem for p in bundled_folder().glob("*.ply"))
    assert stems == sorted(BUNDLED_MESHES)


def test_bundled_extents_match_the_full_meshes():
    table = shared_data() / "ycb" / "MESHES.tsv"
    rows = [line.split("\t") for line in table.read_text().splitlines()[1:]]
    full = {r[0]: np.array([float(v) for v in r[3:6]]) for r in rows}
    for name, mesh in load_meshes().items():
        extent = mesh.get_axis_aligned_bounding_box().get_extent()
        np.testing.assert_allclose(extent, full[name], atol=1.5e-3, err_msg=name)


def test_names_and_order():
    meshes = load_meshes(["058_golf_ball", "025_mug"])
    assert list(meshes) == ["058_golf_ball", "025_mug"]
    assert list(load_meshes("025_mug")) == ["025_mug"]
    with pytest.raises(FileNotFoundError, match=r"'999_nothing' not found.*available: 002_"):
        load_meshes(["025_mug", "999_nothing"])
    with pytest.raises(TypeError, match="names"):
        load_meshes([25])


def write_box(path: Path, size=(0.1, 0.2, 0.3)):
    box = o3d.geometry.TriangleMesh.create_box(*size)
    box.compute_triangle_normals()  # STL needs them
    assert o3d.io.write_triangle_mesh(str(path), box)


def test_folder_of_formats(tmp_path):
    for i, suffix in enumerate((".ply", ".obj", ".stl", ".off")):
        write_box(tmp_path / f"box{i}{suffix}", (0.1, 0.2, 0.3 + i / 100))
    (tmp_path / "notes.txt").write_text("not a mesh, ignored")
    meshes = load_meshes(path=tmp_path)
    assert list(meshes) == ["box0", "box1", "box2", "box3"]
    for i, mesh in enumerate(meshes.values()):
        assert len(mesh.triangles) == 12
        extent = mesh.get_axis_aligned_bounding_box().get_extent()
        np.testing.assert_allclose(extent, [0.1, 0.2, 0.3 + i / 100], atol=1e-6)
    one = load_meshes(path=tmp_path / "box2.stl")
    assert list(one) == ["box2"]
    assert list(load_meshes("box1", path=str(tmp_path))) == ["box1"]


def test_bad_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such mesh folder"):
        load_meshes(path=tmp_path / "missing")
    with pytest.raises(FileNotFoundError, match="no mesh files"):
        load_meshes(path=tmp_path)
    (tmp_path / "junk.ply").write_text("this is no mesh\n")
    with pytest.raises(ValueError, match=r"'junk'.*could not be read as a mesh"):
        load_meshes(path=tmp_path)
    (tmp_path / "junk.ply").unlink()
    xyz = np.random.default_rng(0).random((10, 3)) * 0.1
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    o3d.io.write_point_cloud(str(tmp_path / "points.ply"), cloud)
    with pytest.raises(ValueError, match=r"'points'.*no triangles"):
        load_meshes(path=tmp_path)
    (tmp_path / "points.ply").unlink()
    write_box(tmp_path / "big.ply", (100.0, 200.0, 300.0))
    with pytest.raises(ValueError, match=r"'big'.*300.*millimetres"):
        load_meshes(path=tmp_path)
    (tmp_path / "big.ply").unlink()
    write_box(tmp_path / "twin.ply")
    write_box(tmp_path / "twin.obj")
    with pytest.raises(ValueError, match=r"'twin'.*two files"):
        load_meshes(path=tmp_path)


# The decimation check. Objects whose principal axes are well defined (balls are
# left out: any change, even a 5 degree turn, can swap their box axes).
FIDELITY_MESHES = (
    "003_cracker_box",
    "006_mustard_bottle",
    "019_pitcher_base",
    "025_mug",
    "035_power_drill",
    "051_large_clamp",
    "071_nine_hole_peg_test",
    "005_tomato_soup_can",
)
FIDELITY_GRID = viewpoint_grid(90, 40, offset=(7, 3))  # 16 viewpoints, none on a symmetry


@pytest.fixture(scope="module")
def fidelity_views():
    folder = shared_data() / "ycb"
    small = load_meshes(FIDELITY_MESHES)
    out = {}
    for name in FIDELITY_MESHES:
        full = o3d.io.read_triangle_mesh(str(folder / f"{name}.ply"))
        out[name] = (
            [render_view(full, az, el) for az, el in FIDELITY_GRID],
            [render_view(small[name], az, el) for az, el in FIDELITY_GRID],
            [render_view(full, az + 5, el) for az, el in FIDELITY_GRID],
        )
    return out


def test_decimation_keeps_rendered_points(fidelity_views):
    # stated tolerance: mean surface distance between the two views below 0.5 mm,
    # and under 1 % of the points farther than 5 mm from the other view
    for name, (full, small, _) in fidelity_views.items():
        for a, b in zip(full, small):
            d_ab = cKDTree(b.points).query(a.points)[0]
            d_ba = cKDTree(a.points).query(b.points)[0]
            assert (d_ab.mean() + d_ba.mean()) / 2 < 5e-4, name
            assert (d_ba > 5e-3).mean() < 0.01, name
            assert abs(a.n_points - b.n_points) / a.n_points < 0.03, name


def test_decimation_changes_descriptors_less_than_a_5_degree_turn(fidelity_views):
    from sklearn.pipeline import make_pipeline

    from skslice import PersistenceImager, SlicePersistence, Slicer, ViewNormalizer

    # stated tolerance (the authors' parameters in metres): the slice count of at most
    # 10 % of the views changes; for the others the persistence-image vector moves by a
    # median relative L2 distance under 0.2, and by less than half of what turning the
    # camera 5 degrees (the training grid's step) does to the full mesh's views.
    # Measured: 3 of 128 slice counts changed, median 0.135 against 0.345 for the turn.
    front = make_pipeline(ViewNormalizer(), Slicer(), SlicePersistence())
    imager = PersistenceImager(n_slices=8, pad_value=0.0)
    rel_dec, rel_turn, changed, total = [], [], 0, 0
    for full, small, turned in fidelity_views.values():
        d_full, d_small, d_turned = (front.fit_transform(v) for v in (full, small, turned))
        k_full = np.array([c.n_slices for c in d_full])
        k_small = np.array([c.n_slices for c in d_small])
        same = k_full == k_small
        changed += int((~same).sum())
        total += len(same)
        f, s, t = (np.asarray(imager.fit_transform(d)) for d in (d_full, d_small, d_turned))
        norm = np.linalg.norm(f, axis=1)
        rel_dec.extend((np.linalg.norm(f - s, axis=1) / norm)[same])
        rel_turn.extend(np.linalg.norm(f - t, axis=1) / norm)
    assert changed <= 0.1 * total
    assert np.median(rel_dec) < 0.2
    assert np.median(rel_dec) < 0.5 * np.median(rel_turn)
