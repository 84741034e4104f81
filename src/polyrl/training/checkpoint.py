"""Checkpoints: everything a run needs to continue exactly where it was saved, in a file
that cannot run code when it is read.

A checkpoint is one .npz file, written atomically: the arrays of the state tree as
``polyrl.training.state_encoding`` splits it (format: ``polyrl.training.state_format``), and a
``__meta__`` entry, the UTF-8 bytes (a uint8 array) of a standard JSON object

    {"format": "polyrl-checkpoint", "version": 2, "config": {...}, "state": skeleton}

It is read with ``numpy.load(allow_pickle=False)``, and the skeleton names no class to
import: the state's objects are restored into a *template*, a fresh state of the same
run, whose classes must match the file's. So resuming a run directory someone else wrote
is safe. Version 1 was a pickle (``checkpoint.pkl``); it is never read, and resuming a run
that has one but no ``checkpoint.npz`` is refused.

A checkpoint holds

- the resolved config it belongs to (resuming refuses a checkpoint of another config);
- the learner state and the replay buffers, copied from the device to numpy (a buffer
  that has not wrapped round is stored up to its fill level only, ``pack_buffer``);
- the loop's host state: numpy Generators, the exploration strategies (plain objects of
  numpy arrays and Generators), counters, the block of transitions not yet added.

Checkpoints are taken only where the training env is between episodes, so no simulator
state needs saving: the next episode starts from a reset seeded from a saved stream.

How a run calls it (``polyrl.training.jax_run``): it saves the run's and the loop's state with
their buffers packed (``polyrl.training.session.checkpoint_contents``), and resumes by
building the run's fresh state first and passing it, packed the same way, as the
template; the strategies of that fresh state then hold the saved state.

The learner's static fields (its spec and config) are the template's, checked equal to
the file's, so a checkpoint made for other spaces than the env's is refused.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import jax
import numpy as np

from polyrl import atomic, replay
from polyrl.bounded_read import MiB, read_npz
from polyrl.training.run_dir import LEGACY_CHECKPOINT
from polyrl.training.state_decoding import decode
from polyrl.training.state_encoding import encode

FORMAT = "polyrl-checkpoint"
VERSION = 2
META = "__meta__"  # the npz entry holding the JSON text
META_CAP = 16 * MiB  # a checkpoint's JSON is ~10 kB; its config and skeleton do not grow
# A checkpoint holds what its run holds: a fresh state's arrays, its buffers full, and
# strategies' state, which can grow past its fresh size; the budget doubles the first two
# for that and adds a floor for small runs.
_GROWTH, _FLOOR = 2, 64 * MiB
_ZIP_MAGIC = b"PK\x03\x04"  # how every .npz (a zip archive) starts
_RESTART = "delete it to restart the run from the beginning"


def pack_buffer(buffer: replay.ReplayState) -> dict[str, Any]:
    """A replay buffer as numpy arrays, trimmed to its filled part when it has not wrapped."""
    host = jax.device_get(buffer)
    count, cursor = int(host.count), int(host.cursor)
    filled = _stored_rows(count, cursor, host.capacity)
    arrays = {name: np.asarray(getattr(host, name))[:filled] for name in _BUFFER_ARRAYS}
    if host.bonus is not None:  # a bonus column (VIME's) only where the buffer has one
        arrays[_BONUS] = np.asarray(host.bonus)[:filled]
    return {"capacity": host.capacity, "count": count, "cursor": cursor, "arrays": arrays}


def _stored_rows(count: int, cursor: int, capacity: int) -> int:
    """The rows ``pack_buffer`` stores: up to the fill level until the buffer wraps round
    (then count and cursor part), the whole buffer after."""
    return count if count == cursor else capacity


def unpack_buffer(packed: dict[str, Any]) -> replay.ReplayState:
    """The inverse of ``pack_buffer``, back on the device."""
    arrays = packed["arrays"]
    capacity = int(packed["capacity"])
    full = {}
    for name in (*_BUFFER_ARRAYS, _BONUS):
        if name not in arrays:  # the bonus column of a buffer without one
            continue
        stored = np.asarray(arrays[name])
        store = np.zeros((capacity, *stored.shape[1:]), stored.dtype)
        store[: stored.shape[0]] = stored
        full[name] = store
    return jax.device_put(
        replay.ReplayState(
            **full,
            cursor=np.asarray(packed["cursor"], np.int32),
            count=np.asarray(packed["count"], np.int32),
        )
    )


_BUFFER_ARRAYS = ("obs", "action", "reward", "next_obs", "terminated")
_BONUS = "bonus"  # the optional reward-bonus column (``polyrl.replay.ReplayState.bonus``)
_PACKED_KEYS = {"capacity", "count", "cursor", "arrays"}  # a buffer as pack_buffer gives it


def save(path: str | Path, config: dict[str, Any], state: Any) -> None:
    """Write ``state`` (device arrays are copied to the host) for run ``config`` (JSON data).

    Raises ValueError, naming the node, where ``state`` holds something a checkpoint
    cannot store (``polyrl.training.state_format``); nothing is written then.
    """
    skeleton, arrays = encode(state)
    meta = {"format": FORMAT, "version": VERSION, "config": config, "state": skeleton}
    text = json.dumps(meta, allow_nan=False, separators=(",", ":"))
    buf = io.BytesIO()
    np.savez(buf, **arrays, **{META: np.frombuffer(text.encode("utf-8"), np.uint8)})
    atomic.write_bytes(path, buf.getvalue())


def load(path: str | Path, config: dict[str, Any], template: Any) -> Any | None:
    """The state saved at ``path`` for run ``config``, restored into ``template`` (a fresh
    state of the run, shaped as it was saved; its objects are filled in and returned);
    None where no checkpoint exists.

    Arrays come back as numpy arrays. Raises ValueError for a file that is not a polyrl
    checkpoint, is damaged, is of another format version, belongs to a run with another
    configuration or does not fit ``template``, and for a pickled checkpoint of an older
    polyrl next to ``path`` (which is never opened).
    """
    path = Path(path)
    try:
        arrays = _read_arrays(path, _GROWTH * _full_bytes(template) + _FLOOR)
    except FileNotFoundError:
        legacy = path.with_name(LEGACY_CHECKPOINT)
        if legacy.exists():
            raise ValueError(
                f"{str(legacy)!r} is a pickled checkpoint of an older polyrl; checkpoints "
                f"from before format version {VERSION} cannot be resumed safely (reading one "
                f"could run code), so it is not read: {_RESTART}"
            ) from None
        return None
    except Exception as err:  # a damaged zip or npy raises any of several error types, a
        # member over the budget a ValueError naming it (polyrl.bounded_read)
        raise ValueError(_corrupt(path, err)) from None
    if META not in arrays:
        raise ValueError(f"{str(path)!r} is not a polyrl checkpoint (it has no {META})")
    try:
        payload = _parse_meta(arrays.pop(META))
    except ValueError as err:
        raise ValueError(_corrupt(path, err)) from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{str(path)!r} is not a polyrl checkpoint")
    if payload.get("version") != VERSION:
        raise ValueError(
            f"checkpoint {str(path)!r} has format version {payload.get('version')!r}; "
            f"this polyrl reads version {VERSION}"
        )
    if payload.get("config") != _as_json(config):
        differ = ", ".join(_differences(payload.get("config"), _as_json(config)))
        raise ValueError(
            f"checkpoint {str(path)!r} belongs to another configuration than the run's "
            f"config.json (they differ in: {differ})"
        )
    try:
        state = decode(payload.get("state"), arrays, template)
        _check_buffers(state, template, "state")
        return state
    except (ValueError, RecursionError) as err:
        raise ValueError(
            f"checkpoint {str(path)!r} cannot be restored: {err}; {_RESTART}"
        ) from None


def _check_buffers(node: Any, template: Any, path: str) -> None:
    """Each packed buffer of ``node`` (``pack_buffer``) has its template's capacity, and
    rows, count and cursor that ``pack_buffer`` could have written: decode checks each
    array alone, but not how a buffer's arrays and counters agree."""
    if isinstance(node, dict) and set(node) == _PACKED_KEYS and isinstance(template, dict):
        capacity, count, cursor = (node[k] for k in ("capacity", "count", "cursor"))
        rows = {np.asarray(a).shape[0] for a in node["arrays"].values()}
        if capacity != template["capacity"] or not all(
            type(v) is int for v in (capacity, count, cursor)
        ):
            raise ValueError(
                f"{path}: a replay buffer of capacity {capacity!r} where the run's config "
                f"gives {template['capacity']}"
            )
        filled = _stored_rows(count, cursor, capacity)
        wrapped_ok = count == capacity and 0 <= cursor < capacity
        if not (0 <= count <= capacity and (count == cursor or wrapped_ok)) or rows != {filled}:
            raise ValueError(
                f"{path}: a replay buffer of capacity {capacity} with count {count}, cursor "
                f"{cursor} and {sorted(rows)} rows, which no run writes (it stores "
                f"{filled} rows)"
            )
        return
    if isinstance(node, dict) and isinstance(template, dict):
        for key, value in node.items():
            _check_buffers(value, template.get(key), f"{path}.{key}")
    elif isinstance(node, (list, tuple)) and isinstance(template, (list, tuple)):
        for i, (value, known) in enumerate(zip(node, template, strict=False)):
            _check_buffers(value, known, f"{path}[{i}]")


def _read_arrays(path: Path, max_bytes: int) -> dict[str, np.ndarray]:
    """Every entry of the .npz at ``path``, read without pickle, each checked before it is
    decompressed (``polyrl.bounded_read``): the arrays within ``max_bytes`` together, the
    JSON within ``META_CAP``."""
    with open(path, "rb") as f:
        if f.read(len(_ZIP_MAGIC)) != _ZIP_MAGIC:
            raise ValueError(f"{str(path)!r} is not an .npz archive")
    return read_npz(path, max_bytes, {META: META_CAP})


def _full_bytes(template: Any) -> int:
    """The bytes of ``template``'s arrays, with its packed buffers counted full."""
    _, arrays = encode(template)
    return sum(a.nbytes for a in arrays.values()) + _buffer_bytes(template)


def _buffer_bytes(node: Any) -> int:
    """The bytes of the packed buffers in ``node`` (dicts and lists of them), full."""
    if isinstance(node, dict) and set(node) == _PACKED_KEYS:
        rows = (np.asarray(a) for a in node["arrays"].values())
        return int(node["capacity"]) * sum(
            a.dtype.itemsize * int(np.prod(a.shape[1:])) for a in rows
        )
    if isinstance(node, dict):
        return sum(_buffer_bytes(v) for v in node.values())
    if isinstance(node, (list, tuple)):
        return sum(_buffer_bytes(v) for v in node)
    return 0


def _parse_meta(meta: np.ndarray) -> Any:
    """The JSON in the ``__meta__`` entry, parsed strictly (no NaN or Infinity)."""
    if meta.dtype != np.uint8 or meta.ndim != 1:
        raise ValueError(f"{META} is a {meta.dtype} array of shape {meta.shape}, not uint8 bytes")
    try:
        return json.loads(meta.tobytes().decode("utf-8"), parse_constant=_refuse_constant)
    except RecursionError:  # nested deeper than a checkpoint ever is
        raise ValueError(f"{META} is nested too deeply") from None


def _refuse_constant(name: str) -> None:
    raise ValueError(f"{META} holds {name}, which is not standard JSON")


def _corrupt(path: Path, err: BaseException) -> str:
    return f"checkpoint {str(path)!r} is corrupt ({type(err).__name__}: {err}); {_RESTART}"


def _as_json(config: dict[str, Any]) -> Any:
    """``config`` as it reads back from the file (tuples become lists)."""
    return json.loads(json.dumps(config, allow_nan=False))


def _differences(a: Any, b: Any, prefix: str = "") -> list[str]:
    if not (isinstance(a, dict) and isinstance(b, dict)):
        return [prefix or "everything"] if a != b else []
    out: list[str] = []
    for key in sorted(set(a) | set(b)):
        out += _differences(a.get(key), b.get(key), f"{prefix}{key}.")
    return [d.rstrip(".") for d in out]
