"""grop.PairDataset: the crops as a PyTorch dataset (skipped where torch is not installed)."""
import numpy as np
import pytest

torch = pytest.importorskip("torch")

import grop  # noqa: E402


def test_items_are_the_samples(pairs_path):
    pairs = grop.load_pairs(pairs_path)
    ds = grop.PairDataset(pairs, crop_size=128, masks=True)
    assert len(ds) == len(pairs) and "py-test" in repr(ds)
    for i in (0, 2, 5):
        item, s = ds[i], pairs.sample(i, crop_size=128, masks=True)
        assert item["pair_id"] == s.pair_id and item["object"] == s.object and item["index"] == i
        for role in ("reference", "query"):
            v, t = getattr(s, role), item[role]
            assert t["crop"].dtype == torch.uint8 and tuple(t["crop"].shape) == (3, 128, 128)
            np.testing.assert_array_equal(t["crop"].permute(1, 2, 0).numpy(), v.crop)
            np.testing.assert_array_equal(t["K_crop"].numpy(), v.K_crop)
            assert tuple(t["bbox"].tolist()) == v.bbox.xywh
            assert bool(t["has_mask"]) == (v.mask is not None)
            if v.mask is not None:
                np.testing.assert_array_equal(t["mask"].numpy(), v.mask)
            else:
                assert not t["mask"].any()
        np.testing.assert_array_equal(item["R_gt"].numpy(), s.R_gt)


def test_a_dataloader_with_workers_batches_them(pairs_path):
    pairs = grop.load_pairs(pairs_path)
    ds = grop.PairDataset(pairs_path, channels_first=False, masks=True)
    loader = torch.utils.data.DataLoader(ds, batch_size=4, num_workers=2)
    seen = []
    for batch in loader:
        assert batch["reference"]["crop"].shape[1:] == (256, 256, 3)
        assert batch["reference"]["mask"].shape[1:] == (256, 256)
        assert batch["R_gt"].dtype == torch.float64 and batch["R_gt"].shape[1:] == (3, 3)
        for k, pid in enumerate(batch["pair_id"]):
            s = pairs.sample(pid)
            np.testing.assert_array_equal(batch["query"]["crop"][k].numpy(), s.query.crop)
            seen.append(pid)
    assert seen == [p.id for p in pairs]


def test_transform(pairs_path):
    ds = grop.PairDataset(pairs_path,
                          transform=lambda item: item["reference"]["crop"].float() / 255)
    x = ds[0]
    assert x.dtype == torch.float32 and float(x.max()) <= 1.0


def test_grops_libtorch_methods_run_beside_torch(pairs_path):
    """torch (python3-torch) and GROP's LibTorch module share Debian's LibTorch in one process."""
    import os
    import grop._location
    if not grop._location.TORCH_MODULE or not os.path.exists(grop._location.TORCH_MODULE):
        pytest.skip("built without the LibTorch methods")
    m = grop.Method("regress", threads=1)
    p = m(grop.load_pairs(pairs_path), 0)
    assert p.status == "ok" and p.R.shape == (3, 3)
    assert torch.ones(2).sum().item() == 2.0


def test_workers_started_by_spawn_read_the_list_again(pairs_path):
    """A dataset pickles (its list as the list's path), so spawned workers work too."""
    ds = grop.PairDataset(grop.load_pairs(pairs_path), crop_size=64)
    loader = torch.utils.data.DataLoader(ds, batch_size=6, num_workers=1,
                                         multiprocessing_context="spawn")
    ids = [pid for batch in loader for pid in batch["pair_id"]]
    assert ids == [p.id for p in grop.load_pairs(pairs_path)]
