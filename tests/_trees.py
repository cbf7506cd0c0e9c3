"""Small OCID-layout trees of synthetic scenes, for the tests of the OCID protocol."""

from __future__ import annotations

import csv
import json

import pytest

from skslice.datasets import write_ocid


def synthetic_ocid(scenes, root, extra=(), rename=None):
    """Write the OCID tree of the scenes.

    ``extra`` rows (frame index, label id, object) are appended; ``rename`` = (frame index,
    label id, object) changes the object of one row.
    """
    write_ocid(scenes, root)
    tsv = root / "annotations.tsv"
    with open(tsv, newline="") as fh:
        reader = csv.DictReader(fh, delimiter="\t")
        fields, rows = reader.fieldnames, list(reader)
    stems = sorted({r["frame"] for r in rows})
    if rename is not None:
        i, lid, obj = rename
        (row,) = [r for r in rows if r["frame"] == stems[i] and int(r["label_id"]) == lid]
        row["object"] = obj
    for i, lid, obj in extra:
        rows.append(
            {
                "frame": stems[i],
                "label_id": lid,
                "object": obj,
                "occlusion": "none",
                "hidden_fraction": "0",
            }
        )
    with open(tsv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fields, delimiter="\t", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return tsv


def check_schema(report):
    assert set(report) >= {"sequences", "overall", "per_object", "config"}
    for s in report["sequences"]:
        assert set(s) >= {"path", "n", "correct", "accuracy", "skipped"}
        assert 0 <= s["correct"] <= s["n"]
        if s["n"]:
            assert s["accuracy"] == pytest.approx(s["correct"] / s["n"], abs=1e-4)
    o = report["overall"]
    assert set(o) >= {"n", "correct", "accuracy", "ece", "wrong_confident", "abstained"}
    assert o["ece"] is None or 0 <= o["ece"] <= 1
    assert 0 <= o["wrong_confident"] <= o["n"] - o["correct"]
    assert 0 <= o["abstained"] <= o["n"]
    if "unknown" in report:
        u = report["unknown"]
        assert set(u) == {"n", "rejected", "false_rejects"}
        assert 0 <= u["rejected"] <= u["n"]
        assert u["false_rejects"] <= o["abstained"]
    assert o["n"] == sum(s["n"] for s in report["sequences"])
    assert o["correct"] == sum(s["correct"] for s in report["sequences"])
    assert o["accuracy"] == pytest.approx(o["correct"] / o["n"], abs=1e-4)
    assert sum(c["n"] for c in report["per_object"].values()) == o["n"]
    assert sum(c["correct"] for c in report["per_object"].values()) == o["correct"]
    json.dumps(report)  # plain JSON all through
