"""GROP from Python: the benchmark's pair lists, crops, methods, results and scores.

Everything here runs GROP's own C++ code (the module ``grop._grop``, built with the ``grop``
program from the same sources), so a crop, a results file or a figure is the one ``grop run`` and
``grop eval`` would make, byte for byte::

    import grop
    pairs = grop.load_pairs("pairs/lists/grop-synth-mini.json")    # hash checked
    for sample in pairs.samples():                                   # the crops methods receive
        R = my_model(sample.reference.crop, sample.query.crop,
                     sample.reference.K_crop, sample.query.K_crop)
        ...
    with grop.ResultsWriter("out/mine.csv", pairs, method="mine") as w:
        w.write(sample.pair_id, R, score=0.9)
    print(grop.evaluate(pairs, "out/mine.csv"))                      # `grop eval`'s figures

Errors are :class:`UsageError`, :class:`FormatError` and :class:`IoError` (all :class:`Error`),
whose message is the line ``grop`` prints after ``grop: error:``. ``docs/python.md`` has the rest.
"""
import os as _os

from . import _location

if _location.TORCH_MODULE and "GROP_TORCH_MODULE" not in _os.environ:
    # The LibTorch methods' module (torch_module.h): `grop` finds it from its own folder, a
    # Python process from here.
    _os.environ["GROP_TORCH_MODULE"] = _location.TORCH_MODULE

from . import _grop  # noqa: E402
from ._grop import (  # noqa: E402,F401
    Box,
    Error,
    EvalReport,
    FormatError,
    IoError,
    MethodInfo,
    Metrics,
    Pair,
    PairOutcome,
    PairView,
    Prediction,
    Sample,
    UsageError,
    View,
    read_results,
)

for _t in (Box, Error, EvalReport, FormatError, IoError, MethodInfo, Metrics, Pair, PairOutcome,
           PairView, Prediction, Sample, UsageError, View):
    try:
        _t.__module__ = "grop"  # reprs and tracebacks say grop.Box, grop.FormatError, ...
    except (AttributeError, TypeError):
        pass

__all__ = [
    "Box", "Error", "EvalReport", "FormatError", "IoError", "Method", "MethodInfo", "Metrics",
    "Pair", "PairDataset", "PairList", "PairOutcome", "PairView", "Prediction", "ResultsWriter",
    "Sample", "UsageError", "View", "evaluate", "load_pairs", "methods", "read_results", "run",
    "version", "write_results",
]


def version():
    """The GROP build's version line, as ``grop --version`` prints it."""
    return _grop.version()


__version__ = _grop.version().split()[1]


class PairList:
    """A pair list (``grop-pairs`` v1), read and checked as ``grop`` reads it.

    A sequence of :class:`Pair`: ``len(pairs)``, ``pairs[i]``, ``pairs["pair-id"]``,
    ``for pair in pairs``, ``"pair-id" in pairs``. :meth:`sample` and :meth:`samples` load the
    crops a method receives. Read-only: the list is the benchmark.
    """

    def __init__(self, path):
        """Reads ``path``; a list whose stored sha256 or count does not match its pairs, or with
        any malformed field (a rotation that is not one), raises :class:`FormatError`."""
        self._path = _os.fspath(path)
        self._list = _grop._PairList.load(self._path)  # errors name the path as given
        self._abspath = _os.path.abspath(self._path)

    # The list as read: name, hash, header fields.
    name = property(lambda self: self._list.name, doc="the list's name")
    sha256 = property(lambda self: self._list.sha256, doc="the canonical hash of its pairs")
    averaging = property(lambda self: self._list.averaging, doc='"per-object" or "pooled"')
    dataset = property(lambda self: self._list.dataset, doc="the dataset header (kind, root, ...)")
    protocol = property(lambda self: self._list.protocol, doc="every parameter that made the list")
    path = property(lambda self: self._list.source, doc="the file it was read from")
    root = property(lambda self: self._list.root, doc="the dataset root images are relative to")
    objects = property(lambda self: self._list.objects, doc="object names, sorted")

    def __len__(self):
        return len(self._list)

    def __getitem__(self, key):
        """A :class:`Pair` by index (negative counts from the end) or by id."""
        if isinstance(key, slice):
            return [self._list.pair(i) for i in range(*key.indices(len(self)))]
        return self._list.pair(key)

    def __iter__(self):
        for i in range(len(self)):
            yield self._list.pair(i)

    def __contains__(self, pair_id):
        return isinstance(pair_id, str) and self._list.contains(pair_id)

    def index(self, key):
        """The index of a pair (given by id or as a :class:`Pair`)."""
        return self._list.index(key)

    def sample(self, key, crop_size=None, full_images=None, masks=False, method=None):
        """Loads one pair as a method receives it: a :class:`Sample`.

        ``key``: an index, a pair id or a :class:`Pair`. ``crop_size`` (default 256) and
        ``full_images`` (default False) are what the method wants; given ``method`` (a
        :class:`Method`), they default to that method's. ``masks=True`` also crops each view's
        object mask (``View.mask``) where the view has one. A missing or unreadable image raises
        :class:`IoError` with ``grop run``'s message.
        """
        if method is not None:
            crop_size = method.crop_size if crop_size is None else crop_size
            full_images = method.info.wants_full_images if full_images is None else full_images
        return self._list.sample(key, 256 if crop_size is None else int(crop_size),
                                 bool(full_images), bool(masks))

    def samples(self, crop_size=None, full_images=None, masks=False, method=None):
        """Every pair in list order as a :class:`Sample` (see :meth:`sample`), one at a time."""
        for i in range(len(self)):
            yield self.sample(i, crop_size, full_images, masks, method)

    def __reduce__(self):
        # Pickles as its path (DataLoader workers started with spawn read the list again).
        return (PairList, (self._abspath,))

    def __repr__(self):
        return "PairList(%r, pairs=%d, objects=%d, averaging=%r, sha256=%r)" % (
            self.name, len(self), len(self.objects), self.averaging, self.sha256[:16] + "...")


def load_pairs(path):
    """Reads a pair list, checking its hash: a :class:`PairList` (see there)."""
    return PairList(path)


def _as_list(pairs):
    return pairs if isinstance(pairs, PairList) else PairList(pairs)


def methods():
    """The built-in methods by name: ``{name: MethodInfo}`` (``grop methods``)."""
    return {name: _grop.method_info(name) for name in _grop.method_names()}


class Method:
    """A built-in method, in-process, with checked options.

    ``Method("random", "seed=3")`` takes options as ``grop run --set`` does (``"key=value"``
    strings, parsed by the option's type); keyword arguments also work
    (``Method("random", seed=3)``; a string value is parsed as ``--set`` would parse it), and
    ``options_file`` is ``grop run --options``. Unknown methods, unknown options and bad values
    raise :class:`UsageError` with ``grop``'s message.
    """

    def __init__(self, name, *sets, options_file=None, **options):
        self._m = _grop._Method(name, list(sets), options_file, options)

    name = property(lambda self: self._m.name)
    info = property(lambda self: self._m.info, doc="its :class:`MethodInfo`")
    options = property(lambda self: self._m.options,
                       doc="every option's value, as provenance records them")
    crop_size = property(lambda self: self._m.crop_size, doc="the crop side it takes")

    def predict(self, sample, time_limit_s=0.0):
        """Runs the method on a :class:`Sample` as ``grop run`` does on a pair: a
        :class:`Prediction` with R, score, status and the method's time. As in a run, an
        exception, an R that is not a rotation or a pair over ``time_limit_s`` becomes an
        ``error`` prediction with the message. The sample must have been loaded with this
        method's crop size (``pairs.sample(key, method=m)``)."""
        return self._m.predict(sample, float(time_limit_s))

    def __call__(self, pairs, key, time_limit_s=0.0):
        """Loads pair ``key`` of ``pairs`` for this method and predicts it."""
        return self.predict(_as_list(pairs).sample(key, method=self), time_limit_s)

    def __repr__(self):
        opts = ", ".join("%s=%r" % kv for kv in sorted(self.options.items()))
        return "Method(%r%s)" % (self.name, ", " + opts if opts else "")


def run(method, pairs, out, threads=1, limit=None, resume=False, shard=None, time_limit_s=0.0):
    """``grop run``, in-process: runs ``method`` (a :class:`Method`, or a name) over ``pairs``
    into the results file ``out`` with its provenance, by GROP's runner. Returns the run's
    summary as a dict (selected, ran, ok, fallback, error, interrupted, wall_s, ...).
    ``shard=(i, n)`` is ``--shard i/n``."""
    if not isinstance(method, Method):
        method = Method(method)
    i, n = shard if shard is not None else (0, 1)
    return method._m.run_list(_as_list(pairs)._list, _os.fspath(out), int(threads),
                              -1 if limit is None else int(limit), bool(resume), int(i), int(n),
                              float(time_limit_s))


def _row(pred=None, pair_id=None, R=None, score=None, status="ok", message="", time_s=None):
    if isinstance(pred, Prediction):
        return pred
    if pred is not None:  # the first argument given positionally is the pair id
        pair_id = pred
    if isinstance(pair_id, (Sample, Pair)):
        pair_id = pair_id.pair_id if isinstance(pair_id, Sample) else pair_id.id
    if R is not None and hasattr(R, "detach"):  # a torch tensor
        R = R.detach().cpu().double().numpy()
    return Prediction(pair_id, R, score, status, message, time_s)


class ResultsWriter:
    """Writes a Python method's answers as a GROP results file with its provenance.

    ``ResultsWriter(path, pairs, method="name", options={...})`` opens ``path`` (refusing one
    that exists) and writes the provenance as ``grop run`` does (status ``running``); each
    :meth:`write` appends and flushes one row through GROP's results writer; :meth:`close` (or
    leaving the ``with`` block) marks the run ``complete`` (``interrupted`` when the block ends
    with an exception). ``grop eval``, ``grop report`` and ``grop merge`` then take the file like
    any method's. ``shard=(i, n)`` writes shard i of n (for ``grop merge``).
    """

    def __init__(self, path, pairs, method, options=None, shard=None, source="python"):
        self.pairs = _as_list(pairs)
        i, n = shard if shard is not None else (0, 1)
        self._w = _grop._ResultsWriter(self.pairs._list, _os.fspath(path), method,
                                       options or {}, int(i), int(n), source)

    path = property(lambda self: self._w.path)
    rows = property(lambda self: self._w.rows, doc="rows written so far")
    closed = property(lambda self: self._w.closed)

    def write(self, pair_id, R=None, score=None, status="ok", message="", time_s=None):
        """Appends one row: ``write(pair_id, R, score=..., status=..., message=..., time_s=...)``,
        or ``write(prediction)``. ``pair_id`` may be a :class:`Sample` or :class:`Pair`; ``R``
        (query from reference) a 3x3 array, 9 numbers or a torch tensor.

        Refused, with :class:`FormatError` naming the file, the line and the column, and nothing
        written: a pair the list (or the shard) does not have, a pair written before, an R that
        is missing or not a rotation (within 1e-3) unless ``status="error"``."""
        self._w.write(_row(pair_id, None, R, score, status, message, time_s))

    def close(self):
        """Closes the file; the provenance says ``complete``."""
        self._w.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self._w.close()
        else:
            self._w.abort()
        return False

    def __repr__(self):
        return repr(self._w)


def write_results(path, pairs, predictions, method, options=None, shard=None, source="python"):
    """Writes a whole results file at once: every row is checked first (see
    :meth:`ResultsWriter.write`), so a bad one raises before anything is written."""
    pairs = _as_list(pairs)
    rows = [_row(p) for p in predictions]
    i, n = shard if shard is not None else (0, 1)
    _grop.check_rows(pairs._list, _os.fspath(path), rows, int(i), int(n))
    with ResultsWriter(path, pairs, method, options, shard, source) as w:
        for r in rows:
            w.write(r)
    return len(rows)


def evaluate(pairs, results, present_only=False):
    """Scores results against a pair list exactly as ``grop eval`` does: an :class:`EvalReport`
    (``.overall``, ``.per_object``, ``.outcomes``; ``str()`` is ``grop eval``'s table,
    ``.to_dict()`` its ``--json``).

    ``results``: a results file (its provenance is checked against the list, as ``grop eval``
    does), or predictions in memory (an iterable of :class:`Prediction`, scored as the file
    they would make). A row for a pair the list does not have, or a pair twice, raises
    :class:`FormatError`. ``present_only`` is ``--present-only``."""
    pairs = _as_list(pairs)
    if isinstance(results, (str, bytes, _os.PathLike)):
        return _grop.evaluate_file(pairs._list, _os.fsdecode(results), bool(present_only))
    rows = [_row(p) for p in results]
    return _grop.evaluate_rows(pairs._list, rows, bool(present_only), "<predictions>")


def __getattr__(name):
    # PairDataset needs torch, which the module itself does not: imported on first use.
    if name == "PairDataset":
        from ._dataset import PairDataset
        return PairDataset
    raise AttributeError("module 'grop' has no attribute %r" % name)
