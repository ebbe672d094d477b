"""grop.PairList: reading, checking and indexing a pair list as `grop` does."""
import json
import os
import pickle

import numpy as np
import pytest

import grop


def test_reads_the_list_as_grop_does(pairs_path, cli):
    pairs = grop.load_pairs(pairs_path)
    info = cli.json("pairs", "info", pairs_path, "--json")
    doc = json.load(open(pairs_path))
    assert pairs.name == doc["name"] == "py-test"
    assert pairs.sha256 == doc["sha256"]
    assert pairs.averaging == "per-object"
    assert len(pairs) == doc["count"] == 12
    assert pairs.objects == sorted({p["object"] for p in doc["pairs"]})
    assert info["count"] == len(pairs)
    assert pairs.dataset == doc["dataset"] and pairs.protocol == doc["protocol"]
    assert os.path.samefile(pairs.path, pairs_path)
    for p, d in zip(pairs, doc["pairs"]):
        assert p.id == d["id"] and p.object == d["object"]
        np.testing.assert_array_equal(p.R_gt, np.array(d["R_gt"]).reshape(3, 3))
        assert p.angle_deg == d["angle_deg"]
        for role in ("reference", "query"):
            v, dv = getattr(p, role), d[role]
            assert v.image == dv["image"]
            np.testing.assert_array_equal(v.K, np.array(dv["K"]).reshape(3, 3))
            np.testing.assert_array_equal(v.R, np.array(dv["R"]).reshape(3, 3))
            assert list(v.bbox) == dv["bbox"] and v.inplane_deg == dv["inplane_deg"]
            assert v.extra == {k: x for k, x in dv.items()
                               if k not in ("image", "K", "R", "bbox", "inplane_deg")}


def test_indexing(pairs_path):
    pairs = grop.load_pairs(pairs_path)
    first = pairs[0]
    assert pairs[first.id].id == first.id
    assert pairs[-1].id == pairs[len(pairs) - 1].id
    assert [p.id for p in pairs[1:3]] == [pairs[1].id, pairs[2].id]
    assert first.id in pairs and "nope" not in pairs
    assert pairs.index(first.id) == 0 and pairs.index(pairs[3]) == 3
    with pytest.raises(IndexError):
        pairs[len(pairs)]
    with pytest.raises(KeyError, match='pair "nope" is not in pair list "py-test"'):
        pairs["nope"]
    assert "py-test" in repr(pairs) and first.id in repr(first)
    again = pickle.loads(pickle.dumps(pairs))
    assert again.sha256 == pairs.sha256 and len(again) == len(pairs)


def _edited(pairs_path, tmp_path, edit, name="bad.json"):
    doc = json.load(open(pairs_path))
    edit(doc)
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return str(path)


def test_a_list_that_fails_its_hash_is_refused_as_grop_refuses_it(pairs_path, tmp_path, cli):
    def edit(doc):
        doc["pairs"][0]["reference"]["bbox"][0] += 1.0  # the stored sha256 no longer matches
    bad = _edited(pairs_path, tmp_path, edit)
    code, _, err = cli("pairs", "info", bad)
    assert code == 1 and "sha256" in err
    with pytest.raises(grop.FormatError) as e:
        grop.load_pairs(bad)
    assert str(e.value) == err
    assert isinstance(e.value, grop.Error) and isinstance(e.value, ValueError)


def test_a_rotation_that_is_not_a_rotation_is_refused_as_grop_refuses_it(pairs_path, tmp_path,
                                                                         cli):
    def edit(doc):
        doc["pairs"][2]["query"]["R"][0] *= 1.5
    bad = _edited(pairs_path, tmp_path, edit)
    code, _, err = cli("pairs", "info", bad)
    assert code == 1 and "pairs[2].query.R" in err
    with pytest.raises(grop.FormatError) as e:
        grop.load_pairs(bad)
    assert str(e.value) == err


def test_a_missing_list_is_an_io_error(tmp_path):
    with pytest.raises(grop.IoError) as e:
        grop.load_pairs(tmp_path / "none.json")
    assert isinstance(e.value, OSError) and "none.json" in str(e.value)
