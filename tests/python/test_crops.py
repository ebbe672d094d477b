"""grop.PairList.sample: the crops a method receives, byte for byte.

The reference is GROP's runner itself: `grop run --method exec` hands a plugin (dump_crops.py)
each pair's crops as lossless PNGs with their K_crop, made by the same MakeViewInput a built-in
method's input comes from; the module's crops must equal them exactly."""
import json
import os
import shutil
import sys

import numpy as np
import pytest

import grop
from gropdata import read_png

HERE = os.path.dirname(os.path.abspath(__file__))


def dilate(mask, r):
    out = mask.copy()
    for axis in (0, 1):
        grown = out.copy()
        for d in range(1, r + 1):
            grown |= np.roll(out, d, axis) | np.roll(out, -d, axis)
        out = grown
    return out


def runner_crops(cli, pairs_path, out_dir, *sets):
    dump = os.path.join(str(out_dir), "crops")
    cmd = "%s %s %s" % (sys.executable, os.path.join(HERE, "dump_crops.py"), dump)
    cli("run", "--method", "exec", "--set", "cmd=" + cmd, *sum((["--set", s] for s in sets), []),
        "--pairs", pairs_path, "--out", os.path.join(str(out_dir), "dump.csv"), "--threads", "1",
        check=True)
    return dump


@pytest.mark.parametrize("crop_size", [256, 96])
def test_crops_are_the_runners_byte_for_byte(pairs_path, cli, tmp_path, crop_size):
    dump = runner_crops(cli, pairs_path, tmp_path, "crop_size=%d" % crop_size)
    pairs = grop.load_pairs(pairs_path)
    exec_method = grop.Method("exec", "cmd=true", crop_size=crop_size)
    assert exec_method.crop_size == crop_size
    for i, sample in enumerate(pairs.samples(method=exec_method)):
        assert sample.pair_id == pairs[i].id and sample.index == i
        meta = json.load(open(os.path.join(dump, sample.pair_id + ".json")))
        for role in ("reference", "query"):
            view = getattr(sample, role)
            expected = read_png(os.path.join(dump, "%s.%s.png" % (sample.pair_id, role)))
            assert view.crop.dtype == np.uint8 and view.crop.shape == (crop_size, crop_size, 3)
            assert view.crop.flags["C_CONTIGUOUS"]
            np.testing.assert_array_equal(view.crop, expected)
            np.testing.assert_array_equal(view.K_crop, np.array(meta[role]["K_crop"]).reshape(3, 3))
            pv = getattr(pairs[i], role)
            assert view.bbox == pv.bbox
            np.testing.assert_array_equal(view.K, pv.K)
            assert view.image is None and view.mask is None and view.depth is None
        np.testing.assert_array_equal(sample.R_gt, pairs[i].R_gt)
        assert sample.angle_deg == pairs[i].angle_deg and sample.object == pairs[i].object


def test_full_images_and_masks(pairs_path):
    pairs = grop.load_pairs(pairs_path)
    for i, pair in enumerate(pairs):
        s = pairs.sample(pair, full_images=True, masks=True)
        plain = pairs.sample(i)
        kind = i % 4  # gropdata.make_list: 0 RGB, 1 RGBA + in-plane, 2 RGBA + mask file, 3 grey
        for role in ("reference", "query"):
            v = getattr(s, role)
            np.testing.assert_array_equal(v.crop, getattr(plain, role).crop)
            h, w = (480, 640) if kind in (0, 3) else (256, 256)
            assert v.image.shape == (h, w, 3) and v.image.dtype == np.uint8
            if kind in (0, 3):
                assert v.mask is None
                continue
            assert v.mask.dtype == np.bool_ and v.mask.shape == v.crop.shape[:2]
            # The mask lies on the object's pixels, never on the zero padding outside the box or
            # the image (the objects are coloured disks: hardly a pixel of them is black).
            if v.mask.any():
                assert (v.crop[v.mask].max(axis=1) > 0).mean() > 0.98, (pair.id, role)
            if kind == 1:
                # Composited over black: the object's pixels are the non-black ones, but for
                # the edge of the alpha, blurred by a 3x3 Gaussian (1 source pixel) and then
                # scaled by the crop.
                lit = v.crop.max(axis=2) > 0
                r = int(np.ceil(2 * s.crop_size / max(v.bbox.w, v.bbox.h))) + 1
                assert not (lit & ~dilate(v.mask, r)).any(), (pair.id, role)


def test_a_missing_image_is_the_runners_error(pairs_path, cli, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(os.path.dirname(pairs_path), copy)
    listed = str(copy / "pairs.json")
    pairs = grop.load_pairs(listed)
    os.remove(os.path.join(str(copy), pairs[1].query.image))
    code, _, err = cli("run", "--method", "identity", "--pairs", listed, "--out",
                       tmp_path / "r.csv", "--threads", "1")
    assert code == 1 and pairs[1].query.image in err
    with pytest.raises(grop.IoError) as e:
        pairs.sample(1)
    assert str(e.value) == err
    assert isinstance(e.value, OSError)
    # grop.run stops as grop run does, keeping the rows before it.
    with pytest.raises(grop.Error) as e:
        grop.run("identity", pairs, tmp_path / "py.csv")
    assert str(e.value) == err
    assert [r.pair_id for r in grop.read_results(tmp_path / "py.csv")] == [pairs[0].id]
    pairs.sample(0)  # the others still load


def test_bad_crop_size(pairs_path):
    with pytest.raises(grop.UsageError, match="crop_size"):
        grop.load_pairs(pairs_path).sample(0, crop_size=2)
