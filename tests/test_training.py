"""skslice.training: the configuration, training, and library files (skops, metadata, safety)."""

from __future__ import annotations

import dataclasses
import json
import zipfile

import joblib
import numpy as np
import pytest

import skslice
from skslice import DepthNoise
from skslice._descriptor import DiagramBatch
from skslice.datasets import load_meshes, make_training_views
from skslice.datasets._occlusion import occluded_copies
from skslice.training import (
    LIBRARY_FORMAT,
    TrainingConfig,
    load_library,
    save_library,
    train_library,
    training_groups,
    training_set,
    training_view_kinds,
)
from skslice.training._train import training_diagrams

OBJECTS = ["058_golf_ball", "077_rubiks_cube"]
TINY = TrainingConfig(
    views="grid", azimuth_step=120, elevation_step=80, mirror=False, view_sets=None
)


@pytest.fixture(scope="module")
def meshes():
    return load_meshes(OBJECTS)


@pytest.fixture(scope="module")
def pipe(meshes):
    return train_library(meshes, TINY)


@pytest.fixture(scope="module")
def saved(pipe, tmp_path_factory):
    return save_library(pipe, tmp_path_factory.mktemp("lib") / "lib.skops")


# ---------------------------------------------------------------------------
# TrainingConfig
# ---------------------------------------------------------------------------
def test_config_defaults_and_conversions():
    cfg = TrainingConfig()
    assert (cfg.azimuth_step, cfg.elevation_step, cfg.mirror, cfg.occluded_copies) == (
        20.0,
        20.0,
        True,
        1,
    )
    # the exact grid and 108 table views per mesh through the bundled sensor model
    assert (cfg.views, cfg.noise_fraction, cfg.n_views) == ("grid+table", 0.0, None)
    assert cfg.noise == skslice.SensorModel()
    assert cfg.noise is not TrainingConfig().noise  # a fresh model each time
    assert cfg.view_sets == "viewpoint"
    assert cfg.random_state == 0
    assert TrainingConfig(noise=True).noise == DepthNoise()
    assert TrainingConfig(noise=False).noise is None
    # a noise that no grid view would go through is refused, not silently dropped
    for noise in (DepthNoise(), skslice.SensorModel(erosion=2.0)):
        with pytest.raises(ValueError, match="noise would not be used"):
            TrainingConfig(views="grid", noise=noise)
        assert TrainingConfig(views="grid", noise=noise, noise_fraction=1).noise == noise
    assert TrainingConfig(views="grid").noise_fraction == 0.0  # the exact grid
    assert TrainingConfig(view_sets="none").view_sets is None
    assert TrainingConfig(azimuth_step=np.int64(30)).azimuth_step == 30.0
    assert TrainingConfig(occluded_copies=np.int64(2)).occluded_copies == 2
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.mirror = False  # type: ignore[misc]
    assert hash(cfg) == hash(TrainingConfig())
    assert cfg.replace(mirror=False) == TrainingConfig(mirror=False)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"azimuth_step": 0}, "azimuth_step"),
        ({"distance": -1}, "distance"),
        ({"occluded_copies": -1}, "occluded_copies"),
        ({"occluded_copies": 1.5}, "occluded_copies"),
        ({"view_sets": "random"}, "view_sets"),
        ({"random_state": -3}, "random_state"),
        ({"noise": "yes"}, "noise"),
        ({"pipeline_params": [1]}, "pipeline_params"),
        ({"noise_fraction": 1.5}, "noise_fraction"),
        ({"noise_fraction": -0.1}, "noise_fraction"),
        ({"noise_fraction": 0.5, "views": "table"}, "noise_fraction"),
        ({"noise_fraction": 0.5, "views": "table+occluders"}, "noise_fraction"),
        ({"views": "grid+table", "view_sets": "geometric"}, "view_sets"),
        ({"views": "table+grid"}, "views"),
        ({"views": "grid+table", "n_views": 0}, "n_views"),
        ({"occluded_hidden": (0.6, 0.2)}, "occluded_hidden"),
        ({"occluded_hidden": (0.2, 1.0)}, "occluded_hidden"),
        ({"occluded_hidden": 0.5}, "occluded_hidden"),
    ],
)
def test_config_rejects_bad_values(kwargs, words):
    with pytest.raises((TypeError, ValueError), match=words):
        TrainingConfig(**kwargs)


def test_config_to_dict_is_json_and_names_the_noise():
    d = TrainingConfig(noise=True, pipeline_params={"slice__thickness": 0.05}).to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["noise"].startswith("DepthNoise(")
    assert d["pipeline_params"] == {"slice__thickness": "0.05"}
    assert list(TrainingConfig().to_dict()) == [
        "occluded_copies",
        "azimuth_step",
        "elevation_step",
        "mirror",
        "noise",
        "view_sets",
        "distance",
        "random_state",
        "views",
        "n_views",
        "occluders",
        "focal_jitter",
        "label_band",
        "noise_fraction",
        "occluded_hidden",
    ]
    assert TrainingConfig().to_dict()["occluded_hidden"] == [0.2, 0.6]
    assert TrainingConfig(occluded_hidden=[0.1, 0.8]).occluded_hidden == (0.1, 0.8)


# ---------------------------------------------------------------------------
# training
# ---------------------------------------------------------------------------
def test_a_union_of_views_is_its_grid_part_and_its_table_part():
    model = skslice.SensorModel()
    cfg = TrainingConfig(views="grid+table+occluders", n_views=5, noise=model, noise_fraction=0)
    grid, table = cfg.parts()
    assert grid == cfg.replace(views="grid", noise=None)  # noise_fraction 0: exact grid views
    assert table == cfg.replace(views="table+occluders", noise_fraction=1.0)
    assert grid.view_options()["noise_fraction"] == 0.0
    assert table.table_options() == {**cfg.table_options(), "occluders": 0.5}
    assert TrainingConfig(views="grid+table").table_options()["occluders"] == 0.0
    assert [p.views for p in TrainingConfig(views="grid+table").parts()] == ["grid", "table"]
    for views in ("grid", "table", "table+occluders"):
        assert TrainingConfig(views=views).parts() == (TrainingConfig(views=views),)


def test_the_default_is_the_exact_grid_and_two_thirds_as_many_modelled_table_views():
    cfg = TrainingConfig()
    grid, table = cfg.parts()
    measured = TrainingConfig(
        views="grid+table", noise=skslice.SensorModel(), noise_fraction=0, n_views=108
    )
    assert measured.parts()[1] == table
    assert measured.parts()[0].view_options() == grid.view_options()
    assert table == TrainingConfig(views="table", n_views=108, noise_fraction=1.0)
    assert grid.view_options()["noise_fraction"] == 0.0
    assert table.table_options()["noise"] == skslice.SensorModel()
    # per mesh: 162 grid viewpoints and 108 table views, 4 mirrorings, 2 copies of each
    per_mesh = (162 + 108) * 4 * 2
    groups = training_groups(25 * per_mesh, cfg)
    assert len(set(groups.tolist())) == 25 * (162 + 108)
    with pytest.raises(ValueError, match="162 grid and 108 table views per mesh"):
        training_groups(2 * 162 * 4 * 2, cfg)  # the grid views alone
    # a coarser grid gives fewer table views: two thirds of its viewpoints
    for step, viewpoints, n in [(30, 72, 48), (40, 45, 30), (90, 8, 5)]:
        coarse = cfg.replace(azimuth_step=step, elevation_step=step)
        assert coarse.table_options()["n_views"] == n
        assert coarse.replace(views="table").table_options()["n_views"] == viewpoints


def test_the_grid_alone_is_the_earlier_default(meshes):
    old = dict(views="grid", noise=None, noise_fraction=1.0)
    kw = dict(azimuth_step=120, elevation_step=80)
    grid = TrainingConfig(views="grid", **kw)
    X, y = training_set(meshes, grid)
    X_old, y_old = training_set(meshes, TrainingConfig(**old, **kw))
    assert list(y) == list(y_old)
    assert all(_same(a, b) for a, b in zip(X, X_old, strict=True))


def _union(**changes):
    return TrainingConfig(
        views="grid+table",
        azimuth_step=180,
        elevation_step=80,
        n_views=2,
        noise=skslice.SensorModel(),
        noise_fraction=0.0,
        random_state=4,
    ).replace(**changes)


@pytest.mark.parametrize("mirror", [False, True])
def test_union_training_set_is_the_grid_set_then_the_table_set(meshes, mirror):
    cfg = _union(mirror=mirror)
    X, y = training_set(meshes, cfg)
    grid, table = cfg.parts()
    Xg, yg = training_set(meshes, grid)
    Xt, yt = training_set(meshes, table)
    per_view = 4 if mirror else 1
    # 6 viewpoints of the 180 x 80 degree grid and 2 table views per mesh, each with a copy
    assert len(Xg) == 2 * 6 * per_view * 2
    assert len(Xt) == 2 * 2 * per_view * 2
    assert len(X) == len(Xg) + len(Xt)
    assert list(y) == list(yg) + list(yt)
    assert all(_same(a, b) for a, b in zip(X, Xg + Xt))
    # the grid part is exact (noise_fraction 0), the table part went through the model
    exact, _ = training_set(meshes, grid.replace(noise=None))
    assert all(_same(a, b) for a, b in zip(X[: len(Xg)], exact))
    assert sum(c.occluded is True for c in Xt) >= len(Xt) // 2
    # the same set with two processes
    again, y2 = training_set(meshes, cfg, n_jobs=2)
    assert list(y2) == list(y)
    assert all(_same(a, b) for a, b in zip(X, again))


@pytest.mark.parametrize(
    "noise", [DepthNoise(), skslice.SensorModel(far_erosion=0.78)], ids=["depth", "far"]
)
def test_a_union_through_any_noise_has_an_exact_grid_part(meshes, noise):
    # the grid part of noise_fraction 0 carries no noise (it failed the unused-noise check)
    cfg = _union(noise=noise)
    grid, table = cfg.parts()
    assert grid.noise is None
    assert grid.noise_fraction == 0.0
    assert table.noise == noise
    assert table.table_options()["noise"] == noise
    X, _y = training_set(meshes, cfg)
    exact, _ = training_set(meshes, _union(views="grid", noise=None))
    assert len(X) == len(exact) + 2 * 2 * 4 * 2  # 2 table views per mesh, 4 mirrors, copies
    assert all(_same(a, b) for a, b in zip(X[: len(exact)], exact, strict=False))
    # the table part went through the noise: not the default model's views
    default, _ = training_set(meshes, _union())
    assert not all(_same(a, b) for a, b in zip(X[len(exact) :], default[len(exact) :]))


def test_union_groups_follow_the_grid_groups_with_the_table_groups(meshes):
    cfg = _union(occluded_copies=2)
    # 2 meshes x (6 grid + 2 table viewpoints) x 4 mirrorings x 3 copies
    groups = training_groups(2 * 8 * 4 * 3, cfg)
    grid, table = cfg.parts()
    grid_groups = training_groups(2 * 6 * 4 * 3, grid)
    table_groups = training_groups(2 * 2 * 4 * 3, table)
    assert groups.tolist() == grid_groups.tolist() + (table_groups + 12).tolist()
    assert len(set(groups.tolist())) == 2 * 8
    with pytest.raises(ValueError, match="6 grid and 2 table views per mesh"):
        training_groups(2 * 8 * 4 * 3 + 4, cfg)


@pytest.mark.parametrize("mirror", [False, True])
def test_union_view_kinds_are_the_parts_of_the_training_set(meshes, mirror):
    cfg = _union(mirror=mirror, occluded_copies=2)
    X, _ = training_set(meshes, cfg)
    kinds = training_view_kinds(len(X), cfg)
    grid = cfg.parts()[0]
    n_grid = len(training_set(meshes, grid)[0])
    assert n_grid == 2 * 6 * (4 if mirror else 1) * 3
    assert kinds.tolist() == ["grid"] * n_grid + ["table"] * (len(X) - n_grid)
    # one kind of views: the configuration's
    assert set(training_view_kinds(48, grid).tolist()) == {"grid"}
    assert set(training_view_kinds(16, TrainingConfig(views="table", n_views=2))) == {"table"}
    with pytest.raises(ValueError, match="per mesh"):
        training_view_kinds(len(X) + 4, cfg)


def test_train_library_on_a_union_fits_as_pipeline_fit_does(meshes):
    cfg = _union(mirror=False, view_sets=None)
    pipe = train_library(meshes, cfg, n_jobs=2)
    assert pipe.training_config_ is cfg
    X, y = training_set(meshes, cfg)
    groups = training_groups(len(X), cfg)
    kinds = training_view_kinds(len(X), cfg)
    reference = skslice.slicing_pipeline().fit(
        X, y, library__groups=groups, library__view_kinds=kinds
    )
    assert np.array_equal(reference.predict_proba(X), pipe.predict_proba(X))
    # the automatic threshold is taken on each kind of held-out view
    lib, ref = pipe[-1], reference[-1]
    assert set(lib.auto_thresholds_) <= {
        f"{k} {s}" for k in ("grid", "table") for s in ("whole", "occluded")
    }
    assert lib.auto_thresholds_ == ref.auto_thresholds_
    assert lib.auto_threshold_ == ref.auto_threshold_


def test_training_set_is_the_views_and_their_occluded_copies(meshes):
    cfg = TrainingConfig(
        views="grid", azimuth_step=180, elevation_step=160, mirror=False, occluded_copies=2
    )
    X, y = training_set(meshes, cfg)
    views, names = make_training_views(meshes, **cfg.view_options(), progress=False)
    assert len(X) == 3 * len(views)
    assert list(y) == list(names) * 3
    assert all(np.array_equal(a.points, b.points) for a, b in zip(X, views))
    assert sum(c.occluded is True for c in X[len(views) :]) == 2 * len(views)


def _same(a, b) -> bool:
    return a.n_points == b.n_points and np.array_equal(a.points, b.points)


@pytest.mark.parametrize("fraction", [0.25, 0.5])
def test_noise_fraction_mixes_the_noisy_and_the_exact_views(meshes, fraction):
    model = skslice.SensorModel()
    cfg = TrainingConfig(
        views="grid",
        azimuth_step=90,
        elevation_step=40,
        mirror=False,
        noise=model,
        noise_fraction=1.0,
        occluded_copies=0,
    )
    noisy, _ = training_set(meshes, cfg)
    exact, _ = training_set(meshes, cfg.replace(noise=None))
    mixed, y = training_set(meshes, cfg.replace(noise_fraction=fraction))
    n = len(mixed) // len(OBJECTS)  # 20 viewpoints per mesh
    assert n == 20
    assert len(mixed) == len(noisy) == len(exact)
    from_noisy = np.array([_same(m, a) for m, a in zip(mixed, noisy)])
    from_exact = np.array([_same(m, b) for m, b in zip(mixed, exact)])
    # each view is the noisy or the exact one of its viewpoint, not both (the model drops points)
    assert np.all(from_noisy ^ from_exact)
    for name in OBJECTS:
        assert from_noisy[y == name].sum() == round(fraction * n)
    # the same set with two processes; another seed draws other viewpoints
    again, _ = training_set(meshes, cfg.replace(noise_fraction=fraction), n_jobs=2)
    assert all(_same(a, b) for a, b in zip(mixed, again))
    other, _ = training_set(meshes, cfg.replace(noise_fraction=fraction, random_state=5))
    other_noisy = [not _same(o, b) for o, b in zip(other, exact)]
    assert list(other_noisy) != list(from_noisy)


def test_noise_fraction_ends_are_the_exact_and_the_noisy_sets(meshes):
    cfg = TrainingConfig(
        views="grid",
        azimuth_step=180,
        elevation_step=80,
        mirror=False,
        noise=DepthNoise(),
        noise_fraction=1.0,
    )
    full, _ = training_set(meshes, cfg)
    none, _ = training_set(meshes, cfg.replace(noise=None))
    assert all(
        _same(a, b) for a, b in zip(training_set(meshes, cfg.replace(noise_fraction=1))[0], full)
    )
    # fraction 0 is the exact set (the default sensor model, which it lets through);
    # with another noise it is refused, as that noise would not be used
    exact = cfg.replace(noise=skslice.SensorModel(), noise_fraction=0)
    assert all(_same(a, b) for a, b in zip(training_set(meshes, exact)[0], none))
    with pytest.raises(ValueError, match="noise would not be used"):
        cfg.replace(noise_fraction=0)


def test_occluded_hidden_sets_the_share_each_copy_hides(meshes):
    cfg = TrainingConfig(
        views="grid", azimuth_step=90, elevation_step=40, mirror=False, occluded_copies=1
    )
    for lo, hi in [(0.2, 0.6), (0.5, 0.8)]:
        X, _ = training_set(meshes, cfg.replace(occluded_hidden=(lo, hi)))
        views, copies = X[: len(X) // 2], X[len(X) // 2 :]
        hidden = np.array([1 - c.n_points / v.n_points for v, c in zip(views, copies)])
        assert hidden.min() >= lo - 0.01
        assert hidden.max() <= hi + 0.01
        # 40 uniform draws fill the range: the mean within 0.06 of its middle
        assert abs(hidden.mean() - (lo + hi) / 2) < 0.06
        assert hidden.max() - hidden.min() > 0.6 * (hi - lo)


def _same_diagrams(a, b) -> bool:
    names = ("points", "slice_sizes", "n_slices", "occluded", "face_areas", "viewed_face")
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in names) and list(
        a.view_sets
    ) == list(b.view_sets)


def test_occluded_copies_do_not_depend_on_the_other_views(meshes):
    views, _ = make_training_views(meshes, azimuth_step=120, elevation_step=80, progress=False)
    whole = occluded_copies(views, seed=3)
    parts = occluded_copies(views[:5], seed=3) + occluded_copies(views[5:], seed=3, first=5)
    assert all(np.array_equal(a.points, b.points) for a, b in zip(whole, parts))
    assert all(np.array_equal(a.boundary, b.boundary) for a, b in zip(whole, parts))
    # another seed, other cuts; every copy loses 20-60 % of its points
    other = occluded_copies(views, seed=4)
    assert sum(a.n_points != b.n_points for a, b in zip(whole, other)) > len(views) // 2
    kept = np.array([c.n_points / v.n_points for c, v in zip(whole, views)])
    assert kept.min() >= 0.4 - 1e-3
    assert kept.max() <= 0.8 + 1e-3


@pytest.mark.parametrize("n_jobs", [None, 2])
def test_streamed_diagrams_are_those_of_the_training_set(meshes, n_jobs, monkeypatch):
    import skslice.datasets._training as views_module

    monkeypatch.setattr(views_module, "CHUNK_SIZE", 5)  # several chunks per mesh
    cfg = TrainingConfig(
        views="grid",
        azimuth_step=90,
        elevation_step=80,
        occluded_copies=2,
        occluded_hidden=(0.3, 0.7),
        noise=DepthNoise(),
        noise_fraction=0.5,
        random_state=3,
    )
    X, y = training_set(meshes, cfg)
    ref = DiagramBatch.from_records(skslice.slicing_pipeline()[:3].fit_transform(X))
    got, y_got = training_diagrams(meshes, cfg, skslice.slicing_pipeline()[:3], n_jobs=n_jobs)
    assert list(y_got) == list(y)
    assert _same_diagrams(got, ref)
    assert got.occluded[len(X) // 3 :].all()
    assert not got.occluded[: len(X) // 3].any()


def test_train_library_fits_the_diagram_steps_once(meshes, pipe, monkeypatch):
    from test_fit_in_chunks import count_fits

    X, y = training_set(meshes, TINY)
    reference = skslice.slicing_pipeline()[:3].fit(X, y)  # as Pipeline.fit leaves them
    calls = count_fits(monkeypatch)
    got = train_library(meshes, TINY)
    steps = [step for _, step in got.steps[:3]]
    assert [id(c) for c in calls] == [id(s) for s in steps]  # each once, none other
    for step, ref in zip(steps, [step for _, step in reference.steps]):
        assert vars(step) == vars(ref)
    assert np.array_equal(got.predict_proba(X), pipe.predict_proba(X))


def test_a_bad_diagram_parameter_fails_before_any_view_is_rendered(meshes, monkeypatch):
    from sklearn.utils._param_validation import InvalidParameterError

    import skslice.datasets._training

    def unrendered(*args, **kwargs):
        raise AssertionError("views were rendered")

    monkeypatch.setattr(skslice.datasets._training, "view_chunks", unrendered)
    head = skslice.slicing_pipeline(slice__thickness=-1.0)[:3]
    with pytest.raises(InvalidParameterError, match="thickness"):
        training_diagrams(meshes, TINY, head)


@pytest.mark.parametrize("n_jobs", [None, 2])
def test_streamed_table_diagrams_are_those_of_the_training_set(meshes, n_jobs):
    from skslice.training._train import table_diagrams

    cfg = TrainingConfig(views="table", n_views=3, occluded_copies=2, random_state=3)
    X, y = training_set(meshes, cfg)
    ref = DiagramBatch.from_records(skslice.slicing_pipeline()[:3].fit_transform(X))
    got, y_got = table_diagrams(meshes, cfg, skslice.slicing_pipeline()[:3], n_jobs=n_jobs)
    # 2 meshes x 3 views x 4 mirrorings, then two occluded copies of each
    assert len(y_got) == len(X) == 2 * 3 * 4 * 3
    assert list(y_got) == list(y)
    assert _same_diagrams(got, ref)
    # the union's table part goes this way in train_library: the same fit as Pipeline.fit
    union = cfg.replace(views="grid+table", azimuth_step=180, elevation_step=160, mirror=False)
    pipe = train_library(meshes, union)
    Xu, yu = training_set(meshes, union)
    groups = training_groups(len(Xu), union)
    reference = skslice.slicing_pipeline().fit(Xu, yu, library__groups=groups)
    assert np.array_equal(reference.predict_proba(Xu), pipe.predict_proba(Xu))
    with pytest.raises(ValueError, match="table views"):
        table_diagrams(meshes, union, skslice.slicing_pipeline()[:3])


def test_streamed_training_memory_grows_by_the_diagrams_only(meshes):
    """Peak traced memory of making the diagrams of N and 2N views: the increase is bounded."""
    import tracemalloc

    def peak(step):
        cfg = TrainingConfig(views="grid", azimuth_step=step, elevation_step=20)
        head = skslice.slicing_pipeline()[:3]
        tracemalloc.start()
        got, _ = training_diagrams(meshes, cfg, head)
        size, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top, size, got

    peak(90)  # compile and import once, outside the measurement
    top1, kept1, d1 = peak(40)  # 9 azimuths x 9 elevations x 4 mirrors x 2 per mesh
    top2, kept2, d2 = peak(20)  # twice as many viewpoints
    assert len(d2) == 2 * len(d1)
    diagram_bytes = d2.points.nbytes - d1.points.nbytes + 200 * (len(d2) - len(d1))
    cloud_bytes = 24 * 2000 * (len(d2) - len(d1))  # what the clouds of the extra views hold
    # the clouds of all views are never held: the peak grows by about what is kept
    assert top2 - top1 <= 3 * diagram_bytes + 2**20
    assert top2 - top1 < cloud_bytes / 10
    assert kept2 - kept1 <= 3 * diagram_bytes + 2**20


def test_train_library_fits_the_pipeline_as_pipeline_fit_does(meshes, pipe):
    assert [str(c) for c in pipe.classes_] == OBJECTS
    assert pipe.training_config_ is TINY
    X, y = training_set(meshes, TINY)
    reference = skslice.slicing_pipeline().fit(X, y)
    assert np.array_equal(reference.predict_proba(X), pipe.predict_proba(X))


def test_train_library_params_and_errors(meshes):
    cfg = TINY.replace(pipeline_params={"slice__thickness": 0.05})
    assert train_library(meshes, cfg).get_params()["slice__thickness"] == 0.05
    with pytest.raises(ValueError, match="at least two"):
        train_library({"a": meshes[OBJECTS[0]]}, TINY)
    with pytest.raises(TypeError, match="TrainingConfig"):
        train_library(meshes, {"azimuth_step": 90})


def test_train_library_verbose_reports_on_stderr(meshes, capsys):
    train_library(meshes, TINY, verbose=True)
    out, err = capsys.readouterr()
    assert out == ""
    assert "[fit_in_chunks] images and library" in err


# ---------------------------------------------------------------------------
# library files
# ---------------------------------------------------------------------------
def test_save_and_load_round_trip(pipe, saved, meshes):
    lib = load_library(saved)
    assert lib.objects == OBJECTS
    assert lib.skslice_version == skslice.__version__
    assert lib.training == TINY.to_dict()
    assert lib.created
    assert lib.created.endswith("+00:00")
    assert lib.pipeline.training_config_ == TINY
    X, _ = training_set(meshes, TINY)
    assert np.array_equal(lib.pipeline.predict_proba(X), pipe.predict_proba(X))
    with zipfile.ZipFile(saved) as zf:
        meta = json.loads(zf.read("skslice.json"))
    assert meta["format"] == LIBRARY_FORMAT


def test_a_library_trained_through_the_sensor_model_loads_untrusted(meshes, tmp_path):
    cfg = _union(mirror=False, view_sets=None)
    pipe = train_library(meshes, cfg)
    lib = load_library(save_library(pipe, tmp_path / "union.skops"))
    assert lib.training["views"] == "grid+table"
    assert lib.training["noise"] == "SensorModel()"
    noise = lib.pipeline.training_config_.noise
    assert isinstance(noise, skslice.SensorModel)
    assert noise.get_params() == skslice.SensorModel().get_params()
    assert noise == skslice.SensorModel()
    assert lib.pipeline.training_config_ == cfg
    assert hash(lib.pipeline.training_config_) == hash(cfg)
    assert lib.training == cfg.to_dict()
    X, _ = training_set(meshes, cfg)
    assert np.array_equal(lib.pipeline.predict_proba(X), pipe.predict_proba(X))


def test_the_version_lives_in_one_place():
    from importlib.metadata import version

    assert skslice.__version__ == version("skslice")


def _rewrite(src, dst, member, edit):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, edit(data) if item.filename == member else data)
    return dst


def test_a_tampered_library_is_refused(saved, tmp_path):
    # a type skslice's libraries never hold, as an edit of the file's schema would put it
    def swap(data):
        text = data.decode()
        assert '"__module__": "skslice._slicing"' in text
        return (
            text.replace('"__class__": "Slicer",\n', '"__class__": "Popen",\n')
            .replace('"__module__": "skslice._slicing"', '"__module__": "subprocess"')
            .encode()
        )

    bad = _rewrite(saved, tmp_path / "bad.skops", "schema.json", swap)
    with pytest.raises(ValueError, match=r"subprocess\.Popen.*tampered"):
        load_library(bad)


def test_another_version_names_both(saved, tmp_path):
    def older(data):
        meta = json.loads(data)
        meta["skslice_version"] = "0.0.1"
        return json.dumps(meta).encode()

    old = _rewrite(saved, tmp_path / "old.skops", "skslice.json", older)
    with pytest.raises(ValueError, match=rf"0\.0\.1.*{skslice.__version__}"):
        load_library(old)


def test_a_joblib_library_loads_only_when_trusted(pipe, tmp_path):
    path = tmp_path / "old.joblib"
    joblib.dump(
        {
            "format": LIBRARY_FORMAT,
            "skslice_version": skslice.__version__,
            "pipeline": pipe,
            "objects": OBJECTS,
            "training": TINY.to_dict(),
        },
        path,
    )
    with pytest.raises(ValueError, match=r"not a skops file.*trusted"):
        load_library(path)
    lib = load_library(path, trusted=True)
    assert lib.objects == OBJECTS
    assert lib.pipeline is not None


def test_unreadable_and_foreign_files(tmp_path):
    junk = tmp_path / "junk.skops"
    junk.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(ValueError, match=f"'{junk}' is not"):
        load_library(junk, trusted=True)
    zipped = tmp_path / "other.zip"
    with zipfile.ZipFile(zipped, "w") as zf:
        zf.writestr("a.txt", "hello")
    with pytest.raises(ValueError, match="not an skslice library"):
        load_library(zipped)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_library(tmp_path / "none.skops")


def test_writes_are_atomic(pipe, saved, tmp_path, monkeypatch):
    import skslice.training._files as files

    target = tmp_path / "lib.skops"
    target.write_bytes(saved.read_bytes())
    before = target.read_bytes()

    def broken(fd, mode):
        raise OSError("disk full")

    monkeypatch.setattr(files.os, "fdopen", broken)
    with pytest.raises(OSError, match="disk full"):
        save_library(pipe, target)
    assert target.read_bytes() == before  # the good library is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib.skops"]  # no temporary left


def test_a_library_file_has_the_usual_permissions(pipe, tmp_path):
    import os

    umask = os.umask(0o022)
    try:
        path = save_library(pipe, tmp_path / "lib.skops")
    finally:
        os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_save_library_needs_a_fitted_pipeline(tmp_path):
    with pytest.raises(ValueError, match="fitted"):
        save_library(skslice.slicing_pipeline(), tmp_path / "x.skops")


@pytest.mark.parametrize("n_jobs", [None, 2])
def test_focal_jitter_reaches_the_grid_views_and_the_streamed_training(meshes, n_jobs):
    cfg = TrainingConfig(
        views="grid", azimuth_step=90, elevation_step=80, mirror=False, random_state=4
    )
    jittered = cfg.replace(focal_jitter=0.04)
    assert jittered.view_options()["focal_jitter"] == 0.04
    X, y = training_set(meshes, jittered, n_jobs=n_jobs)
    views, _ = make_training_views(meshes, **jittered.view_options(), progress=False)
    plain, _ = training_set(meshes, cfg)
    n = len(views)
    # the views are make_training_views' jittered ones; their occluded copies cut them
    assert all(np.array_equal(a.points, b.points) for a, b in zip(X[:n], views))
    assert sum(a.n_points == b.n_points for a, b in zip(X[:n], plain[:n])) < n // 2
    # streamed diagrams, chunk by chunk on workers, are those of the training set
    ref = DiagramBatch.from_records(skslice.slicing_pipeline()[:3].fit_transform(X))
    got, y_got = training_diagrams(meshes, jittered, skslice.slicing_pipeline()[:3], n_jobs=n_jobs)
    assert list(y_got) == list(y)
    assert _same_diagrams(got, ref)
    with pytest.raises(ValueError, match="focal_jitter"):
        TrainingConfig(focal_jitter=0.6)
