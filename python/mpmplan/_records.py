"""Result objects of mpmplan: read-only records whose attribute names are the JSON fields.

A result the CLI prints as JSON (fk, ik, dynamics, profile, simulate, plan, pareto) is built from
the library's own JSON writer: ``Record.to_json()`` is the CLI's ``--json`` text, byte for byte,
and ``Record.to_dict()`` the parsed object. Attributes give the same fields as Python values:
lists of numbers become NumPy arrays (JSON null, i.e. a non-finite number, becomes NaN), nested
objects become Records and lists of objects become RecordLists, which also stack a field over
their items (``result.knots.q`` is an (N+1, 5) array, ``result.knots[3].q`` one knot's q).
Batch results (array arguments of n rows) are Records of arrays with a leading axis n.
"""
import copy
import json
import math
import os
import stat
from collections.abc import Sequence

import numpy as np

__all__ = ["Record", "RecordList"]


def _is_number_tree(v):
    if isinstance(v, list):
        return all(_is_number_tree(x) for x in v)
    return v is None or (isinstance(v, (int, float)) and not isinstance(v, str))


def _has_null(v):
    return v is None or (isinstance(v, list) and any(_has_null(x) for x in v))


def _nulls_to_nan(v):
    if isinstance(v, list):
        return [_nulls_to_nan(x) for x in v]
    return math.nan if v is None else v


def _attribute(v):
    """The Python value of one JSON value."""
    if isinstance(v, dict):
        return Record(v)
    if isinstance(v, list):
        if v and all(isinstance(x, dict) for x in v):
            return RecordList([Record(x) for x in v])
        if _is_number_tree(v):
            return np.array(_nulls_to_nan(v), dtype=float if (not v or _has_null(v)) else None)
        return list(v)
    if v is None:
        return math.nan
    return v


def _plain(v):
    """A JSON-ready copy of an attribute value (arrays to lists, NaN/inf to None)."""
    if isinstance(v, Record):
        return v.to_dict()
    if isinstance(v, RecordList):
        return v.to_dict()
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


class Record:
    """A result with read-only attributes named like the fields of the CLI's JSON (SPEC §7).

    ``r.keys()`` lists the fields, ``r["name"]`` equals ``r.name``, ``"name" in r`` tests one,
    ``r.to_dict()`` is the JSON object and ``r.to_json()`` its text (for a result the CLI prints,
    exactly what ``mpm ... --json`` writes on stdout, from the same C++ writer).
    """

    __slots__ = ("_fields", "_json", "_text")

    def __init__(self, fields, _json=None, _text=None):
        if not isinstance(fields, dict):
            raise TypeError(f"Record needs a dict of fields, got {type(fields).__name__}")
        plain_json = _json if _json is not None else (fields if all(
            not isinstance(v, (np.ndarray, Record, RecordList)) for v in fields.values()) else None)
        object.__setattr__(self, "_json", plain_json)
        object.__setattr__(self, "_text", _text)
        object.__setattr__(self, "_fields", {k: _attribute(v) if plain_json is not None else v
                                             for k, v in fields.items()})

    @classmethod
    def from_json(cls, text, overrides=None):
        """The Record of a JSON object's text (``to_json()`` returns ``text`` unchanged).

        overrides: attribute values to use instead of the converted JSON ones (e.g. a NaN
        3-vector where the JSON has null for "no solution"); to_dict()/to_json() are unchanged.
        """
        obj = json.loads(text)
        if not isinstance(obj, dict):
            raise TypeError("Record.from_json needs a JSON object")
        rec = cls(obj, _json=obj, _text=text)
        if overrides:
            rec._fields.update(overrides)
        return rec

    def __getattr__(self, name):
        fields = object.__getattribute__(self, "_fields")
        try:
            return fields[name]
        except KeyError:
            raise AttributeError(f"this result has no field '{name}' (fields: {', '.join(fields)})") from None

    def __setattr__(self, name, value):
        raise AttributeError("results are read-only (copy to_dict() to edit)")

    def __getitem__(self, name):
        return self._fields[name]

    def __contains__(self, name):
        return name in self._fields

    def __dir__(self):
        return sorted(set(self._fields) | {"keys", "to_dict", "to_json", "from_json"})

    def keys(self):
        """The field names."""
        return list(self._fields)

    def to_dict(self):
        """The result as a JSON-ready dict (for CLI results: the parsed ``--json`` object)."""
        if self._json is not None:
            return copy.deepcopy(self._json)
        return {k: _plain(v) for k, v in self._fields.items()}

    def to_json(self, indent=2):
        """The result as JSON text; for CLI results with indent=2, exactly the CLI's stdout."""
        if self._text is not None and indent == 2:
            return self._text
        return json.dumps(self.to_dict(), indent=indent) + "\n"

    def __repr__(self):
        parts = []
        for k, v in self._fields.items():
            if isinstance(v, np.ndarray):
                parts.append(f"{k}=<array {v.shape}>")
            elif isinstance(v, RecordList):
                parts.append(f"{k}=<{len(v)} records>")
            elif isinstance(v, Record):
                parts.append(f"{k}=<record>")
            else:
                parts.append(f"{k}={v!r}")
        return "Record(" + ", ".join(parts) + ")"


class RecordList(Sequence):
    """A list of Records (knots, samples, points, ...) that also stacks a field over them.

    ``lst[k]`` is one Record; ``lst.q`` is ``np.array([r.q for r in lst])`` (for knots: shape
    (N+1, 5)); ``lst.to_dict()`` is the JSON list.
    """

    __slots__ = ("_items", "_stacked")

    def __init__(self, items):
        object.__setattr__(self, "_items", list(items))
        object.__setattr__(self, "_stacked", {})

    def __len__(self):
        return len(self._items)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return RecordList(self._items[i])
        return self._items[i]

    def __getattr__(self, name):
        stacked = object.__getattribute__(self, "_stacked")
        if name not in stacked:
            items = object.__getattribute__(self, "_items")
            if items and name not in items[0]:
                raise AttributeError(f"these records have no field '{name}' (fields: {', '.join(items[0].keys())})")
            values = [getattr(r, name) for r in items]
            try:
                stacked[name] = np.array(values)
            except ValueError:  # ragged: keep the list
                stacked[name] = values
        return stacked[name]

    def __setattr__(self, name, value):
        raise AttributeError("results are read-only (copy to_dict() to edit)")

    def __dir__(self):
        return sorted(set(self._items[0].keys()) if self._items else set()) + ["to_dict"]

    def to_dict(self):
        """The JSON list of the records."""
        return [r.to_dict() for r in self._items]

    def __repr__(self):
        return f"RecordList({len(self)} records)"


# As the C++ readers (mpm::read_input_file): only regular files and pipes, at most 256 MiB.
MAX_INPUT_BYTES = 256 << 20


class UnreadableInput(Exception):
    """An input that is not read at all: a device or socket (/dev/zero would never end), or too large."""


FIFO_WAIT_S = 30.0  # a FIFO that no process opens for writing within this is an error, not a hang


def _read_fifo(path):
    """The bytes of a FIFO, read to its end. A plain open() blocks until a writer comes, forever
    if none does: opened non-blocking, it is polled for data or a writer that came and went, and
    FIFO_WAIT_S without either raises UnreadableInput."""
    import select

    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    try:
        poller = select.poll()
        poller.register(fd, select.POLLIN | select.POLLHUP)
        if not poller.poll(int(FIFO_WAIT_S * 1000)):
            raise UnreadableInput(f"a FIFO that no process writes to (waited {FIFO_WAIT_S:g} s)")
        os.set_blocking(fd, True)  # a writer has been there: read() now waits for data or the end
        chunks, size = [], 0
        while True:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return b"".join(chunks)
            size += len(chunk)
            if size > MAX_INPUT_BYTES:
                raise UnreadableInput(f"larger than {MAX_INPUT_BYTES >> 20} MiB")
            chunks.append(chunk)
    finally:
        os.close(fd)


def read_input_text(path):
    """The UTF-8 text of an input file. UnreadableInput for a device, a socket or a file beyond
    MAX_INPUT_BYTES; OSError and UnicodeDecodeError as open() and read() raise them."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        mode = None  # open() below reports why
    if mode is not None and not (stat.S_ISREG(mode) or stat.S_ISFIFO(mode) or stat.S_ISDIR(mode)):
        kind = ("a character device" if stat.S_ISCHR(mode) else "a block device" if stat.S_ISBLK(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "not a file")
        raise UnreadableInput(f"{kind}, not a regular file")
    if mode is not None and stat.S_ISFIFO(mode):
        return _read_fifo(path).decode("utf-8")
    with open(path, encoding="utf-8") as f:
        text = f.read(MAX_INPUT_BYTES + 1)
    if len(text) > MAX_INPUT_BYTES:
        raise UnreadableInput(f"larger than {MAX_INPUT_BYTES >> 20} MiB")
    return text


def read_text(path):
    """The text of a result file; InputError naming the file when it cannot be read."""
    from ._core import InputError

    try:
        return read_input_text(path)
    except UnreadableInput as e:
        raise InputError(f"{path}: cannot open result file: {e}") from None
    except IsADirectoryError:
        raise InputError(f"{path}: cannot open result file: is a directory") from None
    except OSError as e:
        raise InputError(f"{path}: cannot open result file: {e.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: cannot read result file: not UTF-8 text") from None
