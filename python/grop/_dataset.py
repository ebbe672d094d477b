"""grop.PairDataset: a pair list as a torch.utils.data.Dataset (needs torch; grop itself does not).

Each item is a dict of tensors that torch's default collate batches::

    {"pair_id": str, "object": str, "index": int,
     "R_gt": float64 [3, 3], "angle_deg": float64 [],
     "reference": {"crop": uint8 [3, H, W] (or [H, W, 3] with channels_first=False),
                   "K_crop": float64 [3, 3], "K": float64 [3, 3], "bbox": float64 [4],
                   "mask": bool [H, W], "has_mask": bool [] (masks=True; a view without a
                   mask has an all-False one and has_mask False)},
     "query": {... the same}}

The crops are GROP's (grop.PairList.sample): the bytes a method receives, not a re-implementation.
uint8 stays uint8 (convert with ``crop.float() / 255`` or a ``transform``), so that nothing is
rounded on the way. ``transform``, when given, is called on each item (the dict) and its result
returned.
"""
import torch
from torch.utils.data import Dataset

from . import PairList


class PairDataset(Dataset):
    """A GROP pair list as a map-style PyTorch dataset of the crops methods receive.

    ``PairDataset(pairs, crop_size=256, masks=False, full_images=False, channels_first=True,
    transform=None)``; ``pairs`` is a :class:`grop.PairList` or a path. Works with
    ``torch.utils.data.DataLoader`` and its worker processes (the list is read again in a
    worker started by spawn). ``full_images=True`` adds each view's ``image`` (uint8, the size
    of the view's image: batch with batch_size=1 or a collate_fn when sizes differ).
    """

    def __init__(self, pairs, crop_size=256, masks=False, full_images=False,
                 channels_first=True, transform=None):
        self.pairs = pairs if isinstance(pairs, PairList) else PairList(pairs)
        self.crop_size = int(crop_size)
        self.masks = bool(masks)
        self.full_images = bool(full_images)
        self.channels_first = bool(channels_first)
        self.transform = transform

    def __len__(self):
        return len(self.pairs)

    def _image(self, a):
        t = torch.from_numpy(a)
        return t.permute(2, 0, 1) if self.channels_first else t

    def _view(self, v):
        out = {"crop": self._image(v.crop),
               "K_crop": torch.from_numpy(v.K_crop.copy()),
               "K": torch.from_numpy(v.K.copy()),
               "bbox": torch.tensor(v.bbox.xywh, dtype=torch.float64)}
        if self.full_images:
            out["image"] = self._image(v.image)
        if self.masks:  # always both keys, so that batches of mixed views collate
            has = v.mask is not None
            out["mask"] = (torch.from_numpy(v.mask) if has else
                           torch.zeros(v.crop.shape[:2], dtype=torch.bool))
            out["has_mask"] = torch.tensor(has)
        return out

    def __getitem__(self, index):
        if isinstance(index, torch.Tensor):
            index = int(index)
        s = self.pairs.sample(index, crop_size=self.crop_size, full_images=self.full_images,
                              masks=self.masks)
        item = {"pair_id": s.pair_id, "object": s.object, "index": s.index,
                "R_gt": torch.from_numpy(s.R_gt.copy()),
                "angle_deg": torch.tensor(s.angle_deg, dtype=torch.float64),
                "reference": self._view(s.reference), "query": self._view(s.query)}
        return self.transform(item) if self.transform is not None else item

    def __repr__(self):
        return "PairDataset(%r, crop_size=%d%s)" % (
            self.pairs.name, self.crop_size, ", masks=True" if self.masks else "")
