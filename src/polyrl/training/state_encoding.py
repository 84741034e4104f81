"""``encode``: a state tree split into a JSON skeleton and numpy arrays, without pickle.

The format, and what a tree may hold, is ``polyrl.training.state_format``'s. ``encode``
refuses anything else, and a cycle, with the path of the node. A mutable node reached a
second time is stored as a reference to its first place, so aliases survive. The arrays
returned are the tree's own, not copies.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, NoReturn

import jax
import numpy as np

from polyrl.training.state_format import (
    ARRAY_KINDS,
    BIT_GENERATORS,
    ROOT,
    bit_generator_path,
    child_path,
    class_name,
    is_frozen_dataclass,
    is_named_tuple,
    is_plain_object,
)

_SUPPORTED = (
    "None, bool, int, float, str, lists, tuples, dicts with str keys, bool or numeric "
    "numpy and jax arrays, numpy scalars, Generators and SeedSequences, NamedTuples, "
    "frozen dataclasses and objects made of these"
)


def encode(tree: Any) -> tuple[Any, dict[str, np.ndarray]]:
    """``tree`` as (skeleton: JSON data, a dict for any container; arrays by name).

    Raises ValueError, naming the node's path, for anything ``polyrl.training.state_format``
    does not list, and for a cycle.
    """
    encoder = _Encoder()
    return encoder.node(tree, ROOT), encoder.arrays


def _slots(t: type) -> list[str]:
    """Slot attributes of ``t``'s instances, which their vars() does not hold."""
    names = []
    for cls in t.__mro__:
        slots = cls.__dict__.get("__slots__", ())
        names += [slots] if isinstance(slots, str) else list(slots)
    return [n for n in names if n not in ("__dict__", "__weakref__")]


class _Encoder:
    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}
        # id -> (first path, the node): holding the node keeps its id from being reused by
        # a temporary (a bit generator's state dict) while the tree is encoded.
        self._seen: dict[int, tuple[str, Any]] = {}
        self._open: set[int] = set()  # nodes being encoded: reaching one again is a cycle

    def node(self, x: Any, path: str) -> Any:
        t = type(x)
        if x is None or t in (bool, int, str):
            return x
        if t is float:
            return x if math.isfinite(x) else {"type": "float", "value": repr(x)}
        if isinstance(x, np.generic):
            return {"type": "scalar", "key": self._array(np.asarray(x), path)}
        if isinstance(x, jax.Array):
            return {"type": "array", "key": self._array(self._host(x, path), path)}
        if t is tuple:
            return {"type": "tuple", "items": self._items(x, path)}
        if is_named_tuple(x):
            fields = {
                name: self.node(getattr(x, name), child_path(path, name)) for name in x._fields
            }
            return {"type": "namedtuple", "class": class_name(x), "fields": fields}
        if is_frozen_dataclass(x):
            fields = {
                f.name: self.node(getattr(x, f.name), child_path(path, f.name))
                for f in dataclasses.fields(x)
            }
            return {"type": "dataclass", "class": class_name(x), "fields": fields}
        key = id(x)
        if key in self._open:
            raise ValueError(
                f"{path}: refers back to {self._seen[key][0]}, which holds it; a checkpoint "
                "cannot store a cycle"
            )
        if key in self._seen:
            return {"type": "ref", "path": self._seen[key][0]}
        self._seen[key] = (path, x)
        self._open.add(key)
        try:
            return self._mutable(x, path)
        finally:
            self._open.discard(key)

    def _mutable(self, x: Any, path: str) -> dict[str, Any]:
        t = type(x)
        if t is np.ndarray:
            return {"type": "array", "key": self._array(x, path)}
        if t is list:
            return {"type": "list", "items": self._items(x, path)}
        if t is dict:
            return {"type": "dict", "items": self._named(x, path, "dict key")}
        if t is np.random.Generator:
            return self._generator(x, path)
        if t is np.random.SeedSequence:
            return {
                "type": "seed_sequence",
                "entropy": self.node(x.entropy, child_path(path, "entropy")),
                "spawn_key": self.node(tuple(x.spawn_key), child_path(path, "spawn_key")),
                "pool_size": int(x.pool_size),
                "n_children_spawned": int(x.n_children_spawned),
            }
        if is_plain_object(x):
            if _slots(t):
                _refuse(path, x, f"its slots {', '.join(_slots(t))} are not in its vars()")
            attributes = self._named(vars(x), path, "attribute name")
            return {"type": "object", "class": class_name(x), "attributes": attributes}
        if isinstance(x, dict | list | tuple):
            _refuse(path, x, f"a subclass of {type(x).__mro__[1].__name__}")
        _refuse(path, x)

    def _items(self, xs: list | tuple, path: str) -> list[Any]:
        return [self.node(v, f"{path}[{i}]") for i, v in enumerate(xs)]

    def _named(self, mapping: dict, path: str, what: str) -> dict[str, Any]:
        out = {}
        for name, value in mapping.items():
            if type(name) is not str:
                raise ValueError(
                    f"{path}: {what} {name!r} is a {type(name).__name__}; a checkpoint "
                    "stores str keys only"
                )
            out[name] = self.node(value, child_path(path, name))
        return out

    def _generator(self, rng: np.random.Generator, path: str) -> dict[str, Any]:
        bits = rng.bit_generator
        name = type(bits).__name__
        if BIT_GENERATORS.get(name) is not type(bits):
            _refuse(path, bits, f"a Generator is stored on {', '.join(BIT_GENERATORS)} only")
        seed_sequence = bits.seed_seq
        if type(seed_sequence) is not np.random.SeedSequence:
            _refuse(path, seed_sequence, "its bit generator's seed sequence is no SeedSequence")
        return {
            "type": "generator",
            "bit_generator": name,
            "state": self.node(bits.state, bit_generator_path(path, "state")),
            "seed_sequence": self.node(seed_sequence, bit_generator_path(path, "seed_seq")),
        }

    def _array(self, a: np.ndarray, path: str) -> str:
        if a.dtype.kind not in ARRAY_KINDS:
            raise ValueError(
                f"{path}: an array of dtype {a.dtype} cannot be stored in a checkpoint; "
                "only bool and numeric arrays can (object arrays would need pickle)"
            )
        key = f"a{len(self.arrays)}"
        self.arrays[key] = a
        return key

    @staticmethod
    def _host(x: jax.Array, path: str) -> np.ndarray:
        try:
            return np.asarray(x)
        except TypeError as err:  # typed PRNG keys have no numpy form
            raise ValueError(
                f"{path}: a jax array of dtype {x.dtype} cannot be stored: {err}"
            ) from None


def _refuse(path: str, x: Any, why: str = "") -> NoReturn:
    reason = f" ({why})" if why else ""
    raise ValueError(
        f"{path}: a {class_name(x)} cannot be stored in a checkpoint{reason}; it may hold "
        f"only {_SUPPORTED}"
    )
