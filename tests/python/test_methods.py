"""grop.Method and grop.run: built-in methods in-process, as `grop run` runs them."""
import json

import numpy as np
import pytest

import grop


def test_methods_are_grops(cli):
    listed = cli.json("methods", "--json")
    names = sorted(m["name"] for m in (listed if isinstance(listed, list) else listed["methods"]))
    assert sorted(grop.methods()) == names
    info = grop.methods()["random"]
    assert info.name == "random" and any(o["name"] == "seed" for o in info.options)


def test_options_as_grop_run_takes_them(cli, pairs_path, tmp_path):
    by_set = grop.Method("random", "seed=3")
    assert grop.Method("random", seed=3).options == by_set.options
    assert grop.Method("random", seed="3").options == by_set.options
    cli("run", "--method", "random", "--set", "seed=3", "--pairs", pairs_path, "--out",
        tmp_path / "r.csv", check=True)
    prov = json.load(open(tmp_path / "r.json"))
    assert prov["method"]["options"] == by_set.options
    assert "random" in repr(by_set) and "seed=3" in repr(by_set)


@pytest.mark.parametrize("args", [("nope",), ("random", "seed=abc"), ("random", "colour=red")])
def test_bad_methods_and_options_are_grops_usage_errors(cli, pairs_path, tmp_path, args):
    sets = sum((["--set", s] for s in args[1:]), [])
    code, _, err = cli("run", "--method", args[0], *sets, "--pairs", pairs_path, "--out",
                       tmp_path / "r.csv")
    assert code == 2 and err
    with pytest.raises(grop.UsageError) as e:
        grop.Method(*args)
    assert str(e.value) == err and isinstance(e.value, ValueError)


def test_predictions_are_grop_runs(cli, pairs_path, tmp_path):
    cli("run", "--method", "random", "--set", "seed=5", "--pairs", pairs_path, "--out",
        tmp_path / "cli.csv", "--threads", "1", check=True)
    by_cli = {r.pair_id: r for r in grop.read_results(tmp_path / "cli.csv")}
    pairs = grop.load_pairs(pairs_path)
    m = grop.Method("random", seed=5)
    for sample in pairs.samples(method=m):
        p = m.predict(sample)
        c = by_cli[sample.pair_id]
        assert p.pair_id == c.pair_id and p.status == c.status == "ok"
        np.testing.assert_array_equal(p.R, c.R)
        assert p.time_s >= 0 and p.message == c.message
    # m(pairs, key) loads and predicts in one go
    np.testing.assert_array_equal(m(pairs, 0).R, by_cli[pairs[0].id].R)


def test_a_sample_of_another_crop_size_is_refused(pairs_path):
    pairs = grop.load_pairs(pairs_path)
    with pytest.raises(grop.UsageError, match="crop"):
        grop.Method("identity").predict(pairs.sample(0, crop_size=128))


def test_run_is_grop_run(cli, pairs_path, tmp_path):
    cli("run", "--method", "random", "--set", "seed=2", "--pairs", pairs_path, "--out",
        tmp_path / "cli.csv", check=True)
    summary = grop.run(grop.Method("random", seed=2), pairs_path, tmp_path / "py.csv", threads=2)
    assert summary["ran"] == summary["ok"] == 12 and not summary["interrupted"]

    def rows(path):
        return {r.pair_id: (tuple(r.R.ravel()), r.status, r.message)
                for r in grop.read_results(path)}
    assert rows(tmp_path / "py.csv") == rows(tmp_path / "cli.csv")
    py_prov = json.load(open(tmp_path / "py.json"))
    cli_prov = json.load(open(tmp_path / "cli.json"))
    assert py_prov["method"] == cli_prov["method"] and py_prov["pairs"] == cli_prov["pairs"]
    assert py_prov["status"] == "complete"
    with pytest.raises(grop.UsageError, match="already exists"):
        grop.run("random", pairs_path, tmp_path / "py.csv")


def test_a_libtorch_method_predicts_as_grop_run(cli, pairs_path, tmp_path):
    """The LibTorch methods come from GROP's LibTorch module, which the package points
    GROP_TORCH_MODULE at (grop/_location.py)."""
    import grop._location
    import os
    if not grop._location.TORCH_MODULE or not os.path.exists(grop._location.TORCH_MODULE):
        pytest.skip("built without the LibTorch methods")
    cli("run", "--method", "regress", "--set", "threads=1", "--pairs", pairs_path, "--out",
        tmp_path / "cli.csv", "--limit", "2", check=True)
    by_cli = grop.read_results(tmp_path / "cli.csv")
    m = grop.Method("regress", threads=1)
    pairs = grop.load_pairs(pairs_path)
    for row in by_cli:
        p = m(pairs, row.pair_id)
        assert (p.status, p.message) == (row.status, row.message)
        np.testing.assert_array_equal(p.R, row.R)
        assert p.score == row.score or (p.score is None and row.score is None)
