"""grop.ResultsWriter, write_results and evaluate: GROP's results files and `grop eval`'s
figures, from Python."""
import json
import math
import os

import numpy as np
import pytest

import grop


def rot_y(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def answers(pairs, seed=1):
    """Predictions of every kind: good and bad answers, fallbacks, errors, and pairs left out
    (every fifth pair has no row)."""
    rng = np.random.default_rng(seed)
    out = []
    for i, p in enumerate(pairs):
        if i % 5 == 4:
            continue  # missing
        if i % 6 == 1:
            out.append(grop.Prediction(p.id, status="error", message="could not decide",
                                       time_s=0.5))
            continue
        R = p.R_gt @ rot_y(rng.normal(0, 25))
        status = "fallback" if i % 4 == 2 else "ok"
        out.append(grop.Prediction(p.id, R, score=float(rng.uniform()), status=status,
                                   message="gave up" if status == "fallback" else "",
                                   time_s=float(rng.uniform(0, 0.1))))
    return out


def cli_eval(cli, pairs_path, results, *flags):
    return cli.json("eval", "--pairs", pairs_path, "--results", results, "--json", *flags)


@pytest.mark.parametrize("which", ["pairs_path", "pooled_path"])
def test_written_results_score_as_grop_eval_scores_them(cli, request, tmp_path, which):
    pairs_path = request.getfixturevalue(which)  # per-object and pooled averaging
    pairs = grop.load_pairs(pairs_path)
    preds = answers(pairs)
    out = tmp_path / "mine.csv"
    with grop.ResultsWriter(out, pairs, method="mine", options={"lr": 0.001, "depth": 3}) as w:
        assert "mine" in repr(w)
        for p in preds:
            w.write(p)
        assert w.rows == len(preds)
    assert w.closed
    prov = json.load(open(tmp_path / "mine.json"))
    assert prov["status"] == "complete" and prov["pairs"]["sha256"] == pairs.sha256
    assert pairs.averaging == ("pooled" if which == "pooled_path" else "per-object")
    assert prov["method"]["name"] == "mine"
    assert prov["method"]["options"] == {"lr": 0.001, "depth": 3}
    assert prov["method"]["source"] == "python"

    by_cli = cli_eval(cli, pairs_path, out)
    report = grop.evaluate(pairs, out)
    assert report.to_dict() == by_cli
    assert by_cli["failures"] > 0 and by_cli["fallbacks"] > 0 and by_cli["missing"] > 0
    code, table, _ = cli("eval", "--pairs", pairs_path, "--results", out)
    assert str(report) == table
    # The same predictions in memory score the same.
    assert grop.evaluate(pairs, preds).to_dict() == by_cli
    o = report.overall
    assert (o.n, o.failures, o.fallbacks) == (by_cli["n"], by_cli["failures"], by_cli["fallbacks"])
    assert o.acc30_pct == by_cli["acc30_pct"] and o.median_err_deg == by_cli["median_err_deg"]
    assert set(report.per_object) == set(pairs.objects)
    assert [x.pair_id for x in report.outcomes] == [p.id for p in pairs]
    # --present-only
    assert grop.evaluate(pairs, out, present_only=True).to_dict() == \
        cli_eval(cli, pairs_path, out, "--present-only")
    # Rows read back are the rows written.
    back = grop.read_results(out)
    assert [r.pair_id for r in back] == [p.pair_id for p in preds]
    for a, b in zip(back, preds):
        assert (a.status, a.message, a.score) == (b.status, b.message, b.score)
        assert (a.R is None and b.R is None) or np.array_equal(a.R, b.R)


def test_a_foreign_results_file_scores_as_grop_eval_scores_it(cli, pairs_path, tmp_path):
    """A CSV written by hand, without provenance: a non-rotation R, an unreadable R, nan scores
    and empty times, as another tool might write them."""
    pairs = grop.load_pairs(pairs_path)
    lines = ["pair_id,R,score,time_s,status,message"]
    for i, p in enumerate(pairs):
        R = " ".join(repr(v) for v in (p.R_gt @ rot_y(3 * i)).ravel())
        if i == 0:
            R = " ".join(["2"] * 9)  # not a rotation
        elif i == 1:
            R = "1 0 0"
        elif i == 3:
            continue
        lines.append('%s,%s,%s,%s,%s,"said ""hi"""' % (p.id, R, "nan" if i % 2 else "0.5",
                                                      "" if i == 2 else "0.01",
                                                      "fallback" if i == 5 else "ok"))
    out = tmp_path / "foreign.csv"
    out.write_text("\n".join(lines) + "\n")
    by_cli = cli_eval(cli, pairs_path, out)
    assert by_cli["warnings"] and by_cli["failures"] >= 3
    assert grop.evaluate(pairs, out).to_dict() == by_cli
    back = grop.read_results(out)
    assert back[0].R is None and "orthonormal" in back[0].R_problem


def test_report_and_merge_take_python_results(cli, pairs_path, tmp_path):
    pairs = grop.load_pairs(pairs_path)
    preds = {p.pair_id: p for p in answers(pairs, seed=2)}
    for k in range(2):
        with grop.ResultsWriter(tmp_path / ("s%d.csv" % k), pairs, "mine", shard=(k, 2)) as w:
            for i in range(k, len(pairs), 2):
                pid = pairs[i].id
                w.write(preds.get(pid) or grop.Prediction(pid, status="error", message="none"))
        with pytest.raises(grop.FormatError, match="not in this shard"):
            grop.write_results(tmp_path / "x.csv", pairs, [preds[pairs[1 - k].id]] if
                               pairs[1 - k].id in preds else
                               [grop.Prediction(pairs[1 - k].id, status="error")], "mine",
                               shard=(k, 2))
    cli("merge", "--out", tmp_path / "all.csv", tmp_path / "s0.csv", tmp_path / "s1.csv",
        check=True)
    merged = cli_eval(cli, pairs_path, tmp_path / "all.csv")
    assert merged["n"] == len(pairs) and merged["missing"] == 0
    code, _, err = cli("report", "--results", tmp_path / "all.csv", "--out", tmp_path / "rep",
                       "--no-plots", "--bootstrap", "50")
    assert code == 0, err
    board = open(tmp_path / "rep" / "leaderboard.csv").read()
    assert "mine" in board and "py-test" in board


def _csv_with(pairs, rows, path):
    with open(path, "w") as f:
        f.write("pair_id,R,score,time_s,status,message\n")
        for r in rows:
            f.write(r.to_csv())


@pytest.mark.parametrize("bad", ["unknown pair", "twice"])
def test_a_row_the_list_does_not_take_is_grop_evals_error_and_is_not_written(
        cli, pairs_path, tmp_path, bad):
    pairs = grop.load_pairs(pairs_path)
    good = [grop.Prediction(p.id, p.R_gt) for p in pairs][:3]
    wrong = grop.Prediction("no-such-pair" if bad == "unknown pair" else pairs[1].id, np.eye(3))
    _csv_with(pairs, good + [wrong], tmp_path / "cli.csv")
    code, _, err = cli("eval", "--pairs", pairs_path, "--results", tmp_path / "cli.csv")
    assert code == 1 and err

    out = tmp_path / "py.csv"
    w = grop.ResultsWriter(out, pairs, "mine")
    for r in good:
        w.write(r)
    with pytest.raises(grop.FormatError) as e:
        w.write(wrong)
    assert str(e.value) == err.replace("cli.csv", "py.csv")
    w.close()
    assert [r.pair_id for r in grop.read_results(out)] == [r.pair_id for r in good]

    with pytest.raises(grop.FormatError) as e:
        grop.evaluate(pairs, good + [wrong])
    assert str(e.value) == err.replace(str(tmp_path / "cli.csv"), "<predictions>")

    with pytest.raises(grop.FormatError) as e:
        grop.write_results(tmp_path / "all.csv", pairs, good + [wrong], "mine")
    assert str(e.value) == err.replace("cli.csv", "all.csv")
    assert not os.path.exists(tmp_path / "all.csv") and not os.path.exists(tmp_path / "all.json")


def test_a_rotation_that_is_not_one_is_refused_and_not_written(pairs_path, tmp_path):
    pairs = grop.load_pairs(pairs_path)
    out = tmp_path / "r.csv"
    with grop.ResultsWriter(out, pairs, "mine") as w:
        w.write(pairs[0].id, pairs[0].R_gt)
        with pytest.raises(grop.FormatError) as e:
            w.write(pairs[1].id, 2 * np.eye(3))
        assert str(e.value).startswith(str(out) + ": line 3, column R: R ")
        with pytest.raises(grop.FormatError, match="R is empty"):
            w.write(pairs[1].id)  # status ok needs an R
        with pytest.raises(ValueError, match="3x3"):
            w.write(pairs[1].id, [1, 2])
        w.write(pairs[1].id, status="error", message="no answer")  # allowed
    assert [r.pair_id for r in grop.read_results(out)] == [pairs[0].id, pairs[1].id]
    with pytest.raises(grop.FormatError):
        grop.write_results(tmp_path / "w.csv", pairs, [grop.Prediction(pairs[0].id, np.ones(9))],
                           "mine")
    assert not os.path.exists(tmp_path / "w.csv")


def test_an_existing_file_is_not_overwritten(pairs_path, tmp_path):
    out = tmp_path / "r.csv"
    out.write_text("keep me\n")
    with pytest.raises(grop.UsageError, match="already exists"):
        grop.ResultsWriter(out, pairs_path, "mine")
    assert out.read_text() == "keep me\n"


def test_results_of_another_list_are_refused_as_grop_eval_refuses_them(cli, pairs_path,
                                                                       tmp_path):
    import gropdata
    other = gropdata.make_list(str(tmp_path / "other"), cli.binary, n=4, seed=9, name="other")
    pairs = grop.load_pairs(pairs_path)
    grop.write_results(tmp_path / "r.csv", other, [grop.Prediction(p.id, np.eye(3))
                                                    for p in grop.load_pairs(other)], "mine")
    code, _, err = cli("eval", "--pairs", pairs_path, "--results", tmp_path / "r.csv")
    assert code == 1
    with pytest.raises(grop.FormatError) as e:
        grop.evaluate(pairs, tmp_path / "r.csv")
    assert str(e.value) == err
