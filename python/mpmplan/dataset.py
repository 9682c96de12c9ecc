"""Datasets of offline-optimal trajectories: ``mpm dataset`` in Python, locally or on Dask.

    import mpmplan
    ds = mpmplan.dataset(100, seed=7, N=20)                  # every core of this machine
    ds.records[0].result.knots.q                             # (N+1, 5) of record 0's plan
    ds.write("pairs.jsonl")                                  # the same bytes as `mpm dataset`

    from dask.distributed import Client
    ds = mpmplan.dataset(10000, seed=7, client=Client("tcp://scheduler:8786"), chunk=50)

Record i depends only on (seed, i), so the records are the same whichever machine, worker or
thread solved them; with a client, chunks of indices go to the workers (each calls the C++
solve_dataset_record through the binding) and the records are gathered and sorted by index.
File format, sampling and the CLI: docs/dataset.md.
"""
import json
import math
import operator
import os
import re
import stat
import tempfile

from . import _core
from ._records import Record, RecordList

__all__ = ["Dataset", "dataset", "read_dataset"]


class Dataset:
    """A dataset: ``header`` (dict: format, version, robot_digest, options), ``records`` (a
    RecordList sorted by index: index, start, goal, status, message, redraws, result — the plan
    result contract of SPEC §7) and ``lines`` (the file's lines, header first).

    ``len(ds)``, ``ds[i]`` and iteration go over the records; ``ds.statuses()`` counts them by
    status; ``ds.write(path)`` writes the JSON Lines file of ``mpm dataset`` byte for byte.
    """

    __slots__ = ("header", "records", "_header_line", "_lines")

    def __init__(self, header_line, record_lines):
        pairs = sorted(((json.loads(line)["index"], line) for line in record_lines), key=lambda p: p[0])
        self._header_line = header_line
        self._lines = [line for _, line in pairs]
        self.header = json.loads(header_line)
        self.records = RecordList([Record.from_json(line) for line in self._lines])

    @property
    def lines(self):
        return [self._header_line] + list(self._lines)

    def text(self):
        """The file's text: header line, then one line per record, each ending in a newline."""
        return "".join(line + "\n" for line in self.lines)

    def write(self, path):
        """Writes the dataset file atomically (a temporary file in the same folder, then rename)."""
        path = os.fspath(path)
        if not path:
            raise _core.InputError("path: expected a file name, got an empty string")
        if "\0" in os.fsdecode(path):
            raise _core.InputError("path: contains a NUL character")
        try:
            st = os.stat(path)
        except OSError:
            st = None
        if st is not None and not stat.S_ISREG(st.st_mode):  # as mpm dataset --out: never renamed over
            kind = "is a folder" if stat.S_ISDIR(st.st_mode) else "is not a regular file"
            raise _core.InputError(f"{path}: {kind}, expected a dataset file name")
        folder = os.path.dirname(os.path.abspath(path))
        try:
            fd, tmp = tempfile.mkstemp(prefix=".dataset-", dir=folder)
        except OSError as e:
            raise _core.InputError(f"{path}: cannot write the dataset file: {e.strerror}") from None
        try:
            with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
                f.write(self.text())
            os.replace(tmp, path)
        except BaseException as e:
            if os.path.exists(tmp):
                os.remove(tmp)
            if isinstance(e, OSError):
                raise _core.InputError(f"{path}: cannot write the dataset file: {e.strerror or e}") from None
            raise

    def statuses(self):
        """{status: number of records}."""
        counts = {}
        for r in self.records:
            counts[r.status] = counts.get(r.status, 0) + 1
        return dict(sorted(counts.items()))

    def __len__(self):
        return len(self.records)

    def __getitem__(self, i):
        return self.records[i]

    def __iter__(self):
        return iter(self.records)

    def __repr__(self):
        o = self.header["options"]
        return f"Dataset({len(self)} records, seed {o['seed']}, N {o['N']}, {self.statuses()})"


def _robot_yaml(robot):
    """The robot as YAML text for the workers (a Model object does not travel; its YAML does)."""
    if robot is None:
        return None
    model = robot if isinstance(robot, _core.Model) else _core.load_model(os.fspath(robot))
    return model.to_yaml()


def _solve_chunk(header, robot_yaml, indices):
    """One Dask task: solve `indices` in this worker (module-level, so it pickles by name)."""
    robot = None if robot_yaml is None else _core.model_from_yaml(robot_yaml, "<dataset robot>")
    return _core._solve_dataset_records(header, robot, list(indices))


def _integer(value, name, lo, hi):
    """An integer argument in [lo, hi] (ints and NumPy integers, not bools), as the CLI's options."""
    if isinstance(value, bool) or not hasattr(type(value), "__index__"):
        raise _core.InputError(f"{name}: expected an integer, got '{value}'")
    value = operator.index(value)
    if not lo <= value <= hi:
        raise _core.InputError(f"{name}: must lie in [{lo}, {hi}], got {value}")
    return value


def _shard(shard):
    """(K, M) from a pair of integers or the CLI's text "K/M", with 0 <= K < M <= 1000000."""
    text = shard
    if isinstance(shard, str):
        m = re.fullmatch(r"(\d+)/(\d+)", shard)
        shard = (int(m.group(1)), int(m.group(2))) if m else None
    elif isinstance(shard, (tuple, list)) and len(shard) == 2 and all(
            not isinstance(v, bool) and hasattr(type(v), "__index__") for v in shard):
        shard = (operator.index(shard[0]), operator.index(shard[1]))
        text = f"{shard[0]}/{shard[1]}"
    else:
        shard = None
    if shard is None:
        raise _core.InputError(f"shard: expected (K, M) or 'K/M' (this run is shard K of M, 0 <= K < M), got {text!r}")
    if not (1 <= shard[1] <= 1000000 and 0 <= shard[0] < shard[1]):
        raise _core.InputError(f"shard: expected 0 <= K < M <= 1000000, got '{text}' (shards are numbered from 0)")
    return shard


def dataset(count, seed=1, N=20, client=None, chunk=None, robot=None, *, weights="time-energy",
            time_limit=60.0, threads=0, shard=(0, 1)):
    """Solves `count` random start/goal pairs: ``mpm dataset --count COUNT --seed SEED --N N``.

    client: None solves on this machine with `threads` threads (0: every core); a
    dask.distributed Client sends chunks of `chunk` record indices (default: about four chunks
    per worker thread) to its workers and gathers them. robot: None (the embedded robot), a
    Model or a robot-file path. weights: "time-energy" (thesis case 3), "time", "energy" or
    "W_T,W_U". shard: (K, M) solves the records i with i % M == K, as ``--shard K/M``.
    Returns a Dataset whose records and file are the same either way.
    """
    # The CLI's bounds (--count, --N, --threads, --seed, --shard, --weights, --time-limit).
    count = _integer(count, "count", 1, 2**31 - 1)
    N = _integer(N, "N", 2, 2000)
    threads = _integer(threads, "threads", 0, 4096)
    if isinstance(seed, bool) or not hasattr(type(seed), "__index__") or not 0 <= operator.index(seed) < 2**64:
        raise _core.InputError(f"seed: expected a non-negative integer, got '{seed}'")
    seed = operator.index(seed)
    shard_index, shard_count = _shard(shard)
    if not isinstance(weights, str):
        raise _core.InputError(f"weights: expected time-energy, time, energy or 'W_T,W_U', got {weights!r}")
    if isinstance(time_limit, (bool, str, bytes)) or not hasattr(type(time_limit), "__float__"):
        raise _core.InputError(f"time_limit: expected a number of seconds, got '{time_limit}'")
    if chunk is not None:
        chunk = _integer(chunk, "chunk", 1, 2**31 - 1)
    model = robot if (robot is None or isinstance(robot, _core.Model)) else _core.load_model(robot)
    header = _core._dataset_header(count, seed, N, weights, float(time_limit), shard_index, shard_count, model)
    if client is None:
        return Dataset(header, _core._generate_dataset(header, model, threads))

    indices = list(range(shard_index, count, shard_count))
    if chunk is None:
        workers = max(1, sum(client.nthreads().values()))
        chunk = max(1, math.ceil(len(indices) / (4 * workers)))
    robot_yaml = _robot_yaml(model)
    chunks = [indices[i:i + chunk] for i in range(0, len(indices), chunk)]
    # pure=False: every chunk is its own task even if two were equal (they never are).
    futures = client.map(_solve_chunk, [header] * len(chunks), [robot_yaml] * len(chunks), chunks, pure=False)
    lines = [line for part in client.gather(futures) for line in part]
    return Dataset(header, lines)


def read_dataset(path):
    """Reads a dataset file (``mpm dataset``'s), checked by the library's reader: InputError
    naming the file and the line for a truncated or damaged file."""
    header, lines = _core._read_dataset(path)
    return Dataset(header, lines)
