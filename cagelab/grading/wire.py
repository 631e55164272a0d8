"""The plain-data format in which arguments and results cross between the test process and
the worker that runs student code.

A message is one JSON document (the structure) followed by numpy ``.npy`` blobs (the
arrays), each framed by its length. Reading a message runs no code: JSON is parsed by
``json.loads`` and every blob by ``np.load(..., allow_pickle=False)``, and the decoder
checks every node, dtype and size before building a value. What may cross:

* ``None``, ``bool``, ``int``, ``float``, ``str``;
* numpy arrays of bool, integer or float dtype (and numpy scalars of those), plus unicode
  arrays from the tests to the worker (the tests pass bad input on purpose);
* scipy sparse matrices and arrays (csr, csc, coo), as their index and value arrays;
* tuples, lists and dicts with ``str`` keys of the above, nested (a chapter 5 "state" is a
  dict of arrays and scalars that goes out and comes back).

Anything else (an object, a callable, an ndarray subclass's own behaviour) cannot be
encoded: the sender gets a :class:`WireError` naming the type.
"""
from __future__ import annotations

import io
import json
import os
import select
import struct
import time

import numpy as np

__all__ = ["WireError", "encode", "decode", "send", "receive", "RESULT_KINDS", "ARGUMENT_KINDS"]

#: numpy dtype kinds a result from student code may have: bool, signed, unsigned, float.
RESULT_KINDS = frozenset("biuf")
#: ... and what the tests may send (unicode arrays are a test's bad input).
ARGUMENT_KINDS = frozenset("biufU")

MAX_DEPTH = 32              # nesting of containers
MAX_NODES = 100_000         # values in one message
MAX_BYTES = 1 << 30         # one message, structure and arrays together
MAX_STRING = 1 << 20        # one str
_SPARSE_FORMATS = ("csr", "csc", "coo")
_LENGTH = struct.Struct(">Q")


class WireError(ValueError):
    """A value that may not cross, or a message that is not well formed."""


# --------------------------------------------------------------------------- encoding


def encode(value, kinds=ARGUMENT_KINDS):
    """``(structure, blobs)``: a JSON-able tree and the ``.npy`` bytes of its arrays."""
    blobs = []
    counter = [0]

    def array_blob(a):
        if type(a) is not np.ndarray:   # a subclass is written as the plain array it holds
            a = np.array(a, copy=True, subok=False)
        if a.dtype.kind not in kinds or a.dtype.fields is not None:
            raise WireError(f"an array of dtype {a.dtype} cannot cross (allowed: bool, int, float)")
        buffer = io.BytesIO()
        np.save(buffer, a, allow_pickle=False)
        blobs.append(buffer.getvalue())
        return len(blobs) - 1

    def node(v, depth):
        counter[0] += 1
        if depth > MAX_DEPTH or counter[0] > MAX_NODES:
            raise WireError("the value is nested too deeply or holds too many items")
        if v is None or type(v) in (bool, int, str):
            if type(v) is str and len(v) > MAX_STRING:
                raise WireError("a string longer than 1 MB cannot cross")
            return v
        if type(v) is float:
            return {"t": "float", "v": repr(v)}      # keeps NaN and infinities exact
        if isinstance(v, np.ndarray):
            return {"t": "array", "i": array_blob(v)}
        if isinstance(v, np.generic):
            return {"t": "scalar", "i": array_blob(np.asarray(v))}
        if type(v) in (tuple, list):
            return {"t": type(v).__name__, "v": [node(x, depth + 1) for x in v]}
        if type(v) is dict:
            if not all(type(k) is str for k in v):
                raise WireError("only dicts with str keys can cross")
            return {"t": "dict", "v": {k: node(x, depth + 1) for k, x in v.items()}}
        sparse = _sparse_node(v, array_blob)
        if sparse is not None:
            return sparse
        raise WireError(f"a value of type {type(v).__module__}.{type(v).__qualname__} cannot cross "
                        "(allowed: numbers, str, None, numpy arrays, sparse matrices, and tuples, "
                        "lists and str-keyed dicts of them)")

    return node(value, 0), blobs


def _sparse_node(v, array_blob):
    """The node of a scipy sparse matrix or array, or None when ``v`` is not one."""
    module = type(v).__module__ or ""
    if not module.startswith("scipy.sparse"):
        return None
    import scipy.sparse as sp
    if not sp.issparse(v):
        return None
    fmt = v.format if v.format in _SPARSE_FORMATS else "csr"
    m = v.asformat(fmt)
    kind = "array" if isinstance(v, sp.sparray) else "matrix"
    shape = [int(s) for s in m.shape]
    if fmt == "coo":
        parts = [m.data, m.row, m.col]
    else:
        parts = [m.data, m.indices, m.indptr]
    return {"t": "sparse", "format": fmt, "kind": kind, "shape": shape,
            "parts": [array_blob(np.asarray(p)) for p in parts]}


# --------------------------------------------------------------------------- decoding


def decode(structure, blobs, kinds=RESULT_KINDS):
    """The value of a message, checked node by node (raises :class:`WireError`)."""
    counter = [0]
    arrays = {}

    def array(i):
        if type(i) is not int or not 0 <= i < len(blobs):
            raise WireError("an array reference points nowhere")
        if i not in arrays:
            try:
                a = np.load(io.BytesIO(blobs[i]), allow_pickle=False)
            except Exception as e:      # a malformed blob is the sender's fault, not ours
                raise WireError(f"an array could not be read: {e}") from None
            if type(a) is not np.ndarray or a.dtype.kind not in kinds or a.dtype.fields is not None:
                raise WireError(f"an array of dtype {a.dtype} may not cross (allowed: bool, int, float)")
            arrays[i] = a
        return arrays[i]

    def node(n, depth):
        counter[0] += 1
        if depth > MAX_DEPTH or counter[0] > MAX_NODES:
            raise WireError("the value is nested too deeply or holds too many items")
        if n is None or type(n) in (bool, int, str):
            return n
        if type(n) is not dict or type(n.get("t")) is not str:
            raise WireError(f"unexpected node {type(n).__name__}")
        tag = n["t"]
        if tag == "float":
            return float(_str(n.get("v")))
        if tag == "array":
            return array(n.get("i"))
        if tag == "scalar":
            a = array(n.get("i"))
            if a.ndim != 0:
                raise WireError("a numpy scalar must be 0-dimensional")
            return a[()]
        if tag in ("tuple", "list"):
            items = n.get("v")
            if type(items) is not list:
                raise WireError(f"a {tag} must hold a list")
            values = [node(x, depth + 1) for x in items]
            return tuple(values) if tag == "tuple" else values
        if tag == "dict":
            items = n.get("v")
            if type(items) is not dict:
                raise WireError("a dict must hold an object")
            return {_str(k): node(x, depth + 1) for k, x in items.items()}
        if tag == "sparse":
            return _sparse_value(n, array)
        raise WireError(f"unknown node type {tag!r}")

    return node(structure, 0)


def _str(v):
    if type(v) is not str:
        raise WireError("expected a string")
    return v


def _sparse_value(n, array):
    """A scipy sparse matrix rebuilt from its checked index and value arrays."""
    import scipy.sparse as sp
    fmt, kind, shape, parts = n.get("format"), n.get("kind"), n.get("shape"), n.get("parts")
    if fmt not in _SPARSE_FORMATS or kind not in ("array", "matrix") or type(parts) is not list \
            or len(parts) != 3 or type(shape) is not list or len(shape) != 2 \
            or not all(type(s) is int and s >= 0 for s in shape):
        raise WireError("a malformed sparse matrix")
    data, a, b = (array(p) for p in parts)
    if a.dtype.kind not in "iu" or b.dtype.kind not in "iu" or data.ndim != 1 or a.ndim != 1 or b.ndim != 1:
        raise WireError("a sparse matrix needs integer index arrays and 1-D parts")
    cls = getattr(sp, f"{fmt}_{kind}")
    try:
        m = cls((data, (a, b)), shape=tuple(shape)) if fmt == "coo" else cls((data, a, b), shape=tuple(shape))
        if fmt != "coo":
            m.check_format(full_check=True)
        elif len(a) and (a.min() < 0 or b.min() < 0 or a.max() >= shape[0] or b.max() >= shape[1]):
            raise ValueError("an index is out of range")
    except ValueError as e:
        raise WireError(f"a malformed sparse matrix: {e}") from None
    return m


# --------------------------------------------------------------------------- framing


def send(fd, header, value=None, kinds=ARGUMENT_KINDS, deadline=None):
    """Write one message: ``header`` (a dict of plain JSON) with ``value`` encoded into it."""
    structure, blobs = encode(value, kinds) if value is not None else (None, [])
    document = json.dumps({"header": header, "value": structure, "blobs": len(blobs)}).encode()
    total = len(document) + sum(map(len, blobs))
    if total > MAX_BYTES:
        raise WireError(f"a message of {total / 2**20:.0f} MB is larger than the limit of "
                        f"{MAX_BYTES / 2**20:.0f} MB")
    frames = [_LENGTH.pack(len(document)), document]
    for blob in blobs:
        frames += [_LENGTH.pack(len(blob)), blob]
    _write_all(fd, b"".join(frames), deadline)


def receive(fd, kinds=RESULT_KINDS, deadline=None):
    """Read one message; return ``(header, value)``. Raises :class:`EOFError` when the other
    side has gone, :class:`TimeoutError` past ``deadline`` (a ``time.monotonic`` value)."""
    budget = [MAX_BYTES]
    document = _read_frame(fd, budget, deadline)
    try:
        message = json.loads(document)
    except (ValueError, UnicodeDecodeError) as e:
        raise WireError(f"a message that is not JSON: {e}") from None
    if type(message) is not dict or type(message.get("header")) is not dict \
            or type(message.get("blobs")) is not int or not 0 <= message["blobs"] <= MAX_NODES:
        raise WireError("a message without its header")
    blobs = [_read_frame(fd, budget, deadline) for _ in range(message["blobs"])]
    value = decode(message.get("value"), blobs, kinds)
    return message["header"], value


def _read_frame(fd, budget, deadline):
    (length,) = _LENGTH.unpack(_read_exact(fd, _LENGTH.size, deadline))
    if length > budget[0]:
        raise WireError(f"a message larger than the limit of {MAX_BYTES / 2**20:.0f} MB")
    budget[0] -= length
    return _read_exact(fd, length, deadline)


def _wait(fd, deadline, write=False):
    """Block until ``fd`` is ready, or raise TimeoutError once ``deadline`` has passed."""
    if deadline is None:
        return
    remaining = deadline - time.monotonic()
    ready = select.select([], [fd], [], max(0.0, remaining)) if write else \
        select.select([fd], [], [], max(0.0, remaining))
    if not any(ready):
        raise TimeoutError


def _read_exact(fd, n, deadline):
    chunks, got = [], 0
    while got < n:
        _wait(fd, deadline)
        try:
            chunk = os.read(fd, min(n - got, 1 << 20))
        except BlockingIOError:
            continue
        if not chunk:
            raise EOFError("the other side closed the channel")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _write_all(fd, data, deadline):
    view = memoryview(data)
    while view:
        _wait(fd, deadline, write=True)
        try:
            written = os.write(fd, view)
        except BlockingIOError:         # a non-blocking pipe that is full: wait again
            continue
        except BrokenPipeError:
            raise EOFError("the other side closed the channel") from None
        view = view[written:]
