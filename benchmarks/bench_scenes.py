"""Extraction of object clouds from synthetic cluttered scenes and from the real OCID frames.

Prints: on N synthetic scenes of YCB meshes, the share of objects at least
30 % visible that ``extract_objects`` finds, and the agreement of its ``occluded`` flag with the
ground truth "hidden fraction > 10 %"; then the agreement of the flags with the ``occlusion``
column of ../shared/data/ocid/annotations.tsv (partial/heavy = occluded).

    PYTHONPATH=. python benchmarks/bench_scenes.py [n_scenes] [seed]
"""

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = next(
    (
        p
        for p in (ROOT.parent / "shared" / "data", ROOT.parents[1] / "shared" / "data")
        if p.is_dir()
    ),
    ROOT.parent / "shared" / "data",
)

# the objects of OCID's YCB10 subset and a few more household shapes
NAMES = [
    "003_cracker_box",
    "004_sugar_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "007_tuna_fish_can",
    "008_pudding_box",
    "009_gelatin_box",
    "010_potted_meat_can",
    "019_pitcher_base",
    "021_bleach_cleanser",
    "024_bowl",
    "025_mug",
    "035_power_drill",
    "036_wood_block",
    "055_baseball",
    "061_foam_brick",
    "071_nine_hole_peg_test",
    "077_rubiks_cube",
]


def load_meshes(names=NAMES):
    import open3d as o3d

    meshes = {}
    for n in names:
        p = DATA / "ycb" / f"{n}.ply"
        if p.is_file():
            meshes[n] = o3d.io.read_triangle_mesh(str(p))
    return meshes


def real_agreement():
    from skslice.datasets import read_ocid
    from skslice.scene import extract_objects

    agree = total = 0
    rows = []
    for f in read_ocid(DATA / "ocid"):
        clouds = {c.instance_id: c for c in extract_objects(f.depth, f.labels, ignore=f.ignore)}
        for r in f.annotations:
            c = clouds.get(r["label_id"])
            if c is None:
                continue
            truth = r["occlusion"] != "none"
            total += 1
            agree += c.occluded == truth
            if c.occluded != truth:
                rows.append((f.stem, r["label_id"], r["object"], r["occlusion"], c.occluded))
    return agree, total, rows


def main(n_scenes=200, seed=2):
    from skslice.datasets import make_cluttered_scenes
    from skslice.evaluation import extraction_scores

    meshes = load_meshes()
    if not meshes:
        print(f"no YCB meshes under {DATA / 'ycb'}")
        return
    t0 = time.perf_counter()
    scenes = make_cluttered_scenes(meshes, n_scenes, random_state=seed)
    t1 = time.perf_counter()
    s = extraction_scores(scenes)
    t2 = time.perf_counter()
    hidden = np.array([o.hidden_fraction for sc in scenes for o in sc.objects])
    print(
        f"{n_scenes} synthetic scenes (seed {seed}, {len(meshes)} YCB meshes, "
        f"{hidden.size} objects): {t1 - t0:.1f} s to render, {t2 - t1:.1f} s to extract"
    )
    print(
        f"  hidden fraction: {np.mean(hidden > 0.1):.1%} of objects > 10 %, "
        f"{np.mean(hidden > 0.5):.1%} > 50 %, {np.mean(hidden > 0.7):.1%} > 70 %"
    )
    print(f"  found: {s['found']:.1%} of the {s['n_visible']} objects at least 30 % visible")
    print(
        f"  occlusion flag = (hidden > 10 %): {s['flag_agreement']:.1%} of the "
        f"{s['n_extracted']} extracted objects ({s['flag_agreement_visible']:.1%} of those "
        "at least 30 % visible)"
    )
    if (DATA / "ocid" / "YCB10").is_dir():
        agree, total, rows = real_agreement()
        print(f"real OCID frames: occlusion flag = annotation (partial/heavy): {agree}/{total}")
        for r in rows:
            print("  disagree:", *r)


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:]]
    main(*args)
