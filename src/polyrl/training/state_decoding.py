"""``decode``: a state tree rebuilt from its JSON skeleton and numpy arrays, into a template.

The format is ``polyrl.training.state_format``'s. Nothing in the skeleton names a class to
import or call: each object, dataclass and NamedTuple the file holds is restored into the
template's at the same place, which must be of the class the file names; plain data comes
from the file alone. The given arrays are put into the tree, not copied, and the
template's objects are written into and returned.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import jax
import numpy as np

from polyrl.training.state_format import (
    ARRAY_KINDS,
    BIT_GENERATORS,
    NON_FINITE,
    ROOT,
    SHARED_KINDS,
    bit_generator_path,
    child_path,
    class_name,
    kind_needing_template,
)

_NOTHING = object()  # the template has no node at this place


def decode(skeleton: Any, arrays: Mapping[str, np.ndarray], template: Any) -> Any:
    """The tree ``encode`` gave ``skeleton`` and ``arrays`` for, restored into ``template``.

    ``template`` is a tree of the same shape (a fresh state of the same run): its objects,
    dataclasses and NamedTuples at the places where the file has them give their types
    and are filled in. Raises ValueError, naming the path, where the file's node does not
    fit the template's (another class or kind, another static field, an object where the
    template holds None or nothing) or is malformed.
    """
    return _Decoder(arrays).node(skeleton, template, ROOT)


def _static(field: dataclasses.Field) -> bool:
    """A flax struct field that is no pytree node: part of the state's type, not its data."""
    return field.metadata.get("pytree_node", True) is False


class _Decoder:
    def __init__(self, arrays: Mapping[str, np.ndarray]) -> None:
        self.arrays = arrays
        self._done: dict[str, Any] = {}  # path -> decoded mutable node, for references

    def node(self, node: Any, template: Any, path: str) -> Any:
        if node is None:  # an object not made yet when saved (or dropped) is None, as saved
            return None
        expected = kind_needing_template(template)
        if type(node) in (bool, int, float, str):
            kind = None
        else:
            kind = node.get("type") if isinstance(node, dict) else None
            if not isinstance(kind, str) or kind not in _HANDLERS:
                raise _malformed(path, "a node of no known type")
        if expected is not None and kind not in (expected, "ref"):
            raise ValueError(
                f"{path}: the file holds {_describe(node)} where the template holds a "
                f"{class_name(template)}"
            )
        if kind is None:
            return node
        value = _HANDLERS[kind](self, node, template, path)
        if kind in SHARED_KINDS:
            self._done[path] = value
        return value

    def _float(self, node: dict, template: Any, path: str) -> float:
        value = node.get("value")
        if not isinstance(value, str) or value not in NON_FINITE:
            raise _malformed(path, f"float value {value!r}")
        return NON_FINITE[value]

    def _array(self, node: dict, template: Any, path: str) -> np.ndarray:
        key = node.get("key")
        a = self.arrays.get(key) if isinstance(key, str) else None
        if not isinstance(a, np.ndarray) or a.dtype.kind not in ARRAY_KINDS:
            raise _malformed(path, f"array {key!r} missing or not a bool or numeric array")
        _check_fits(a, template, path)
        return a

    def _scalar(self, node: dict, template: Any, path: str) -> np.generic:
        a = self._array(node, template, path)
        if a.ndim != 0:
            raise _malformed(path, f"numpy scalar stored with shape {a.shape}")
        return a[()]

    def _list(self, node: dict, template: Any, path: str) -> list:
        items = _get(node, "items", list, path)
        # Elements pair with the template's by position; those past its end (a list that
        # grew) have none, which plain data does not need.
        known = template if type(template) in (list, tuple) else ()
        return [
            self.node(v, known[i] if i < len(known) else _NOTHING, f"{path}[{i}]")
            for i, v in enumerate(items)
        ]

    def _tuple(self, node: dict, template: Any, path: str) -> tuple:
        return tuple(self._list(node, template, path))

    def _dict(self, node: dict, template: Any, path: str) -> dict:
        items = _get(node, "items", dict, path)
        known = template if type(template) is dict else {}
        return {
            k: self.node(v, known.get(k, _NOTHING), child_path(path, k)) for k, v in items.items()
        }

    def _named_tuple(self, node: dict, template: Any, path: str) -> tuple:
        fields = self._matching(node, template, "fields", list(template._fields), path)
        values = [
            self.node(fields[name], getattr(template, name), child_path(path, name))
            for name in template._fields
        ]
        return type(template)._make(values)

    def _dataclass(self, node: dict, template: Any, path: str) -> Any:
        names = [f.name for f in dataclasses.fields(template)]
        fields = self._matching(node, template, "fields", names, path)
        init, later = {}, {}
        for field in dataclasses.fields(template):
            here, current = child_path(path, field.name), getattr(template, field.name)
            value = self.node(fields[field.name], current, here)
            if _static(field):
                # Part of the state's type (jit retraces on it), so the template's own is
                # kept; it must equal the file's, or the arrays may not fit it.
                if value != current:
                    raise ValueError(
                        f"{here}: the file's {value!r} differs from the template's {current!r}"
                    )
                value = current
            (init if field.init else later)[field.name] = value
        restored = dataclasses.replace(template, **init)
        for name, value in later.items():
            object.__setattr__(restored, name, value)  # frozen: how dataclasses set fields
        return restored

    def _object(self, node: dict, template: Any, path: str) -> Any:
        attributes = self._matching(node, template, "attributes", None, path)
        known = vars(template)
        decoded = {
            k: self.node(v, known.get(k, _NOTHING), child_path(path, k))
            for k, v in attributes.items()
        }
        # Exactly the file's attributes, as unpickling gives: an object may set some only
        # once used (a chain's block of points), which a fresh template has not yet.
        known.clear()
        known.update(decoded)
        return template

    def _generator(self, node: dict, template: Any, path: str) -> np.random.Generator:
        name = node.get("bit_generator")
        if not isinstance(name, str) or name not in BIT_GENERATORS:
            raise ValueError(
                f"{path}: bit generator {name!r} is not one a checkpoint restores "
                f"(allowed: {', '.join(BIT_GENERATORS)})"
            )
        state = self.node(node.get("state"), _NOTHING, bit_generator_path(path, "state"))
        seed_sequence = self.node(
            node.get("seed_sequence"), _NOTHING, bit_generator_path(path, "seed_seq")
        )
        if type(state) is not dict or type(seed_sequence) is not np.random.SeedSequence:
            raise _malformed(path, "Generator without a state dict and a SeedSequence")
        bits = BIT_GENERATORS[name](seed_sequence)
        try:
            bits.state = state
        except (TypeError, ValueError, KeyError) as err:
            raise ValueError(
                f"{path}: invalid {name} state ({type(err).__name__}: {err})"
            ) from None
        return np.random.Generator(bits)

    def _seed_sequence(self, node: dict, template: Any, path: str) -> np.random.SeedSequence:
        entropy = self.node(node.get("entropy"), _NOTHING, child_path(path, "entropy"))
        spawn_key = self.node(node.get("spawn_key"), _NOTHING, child_path(path, "spawn_key"))
        pool_size = _get(node, "pool_size", int, path)
        children = _get(node, "n_children_spawned", int, path)
        try:
            return np.random.SeedSequence(
                entropy, spawn_key=spawn_key, pool_size=pool_size, n_children_spawned=children
            )
        except (TypeError, ValueError) as err:
            raise ValueError(
                f"{path}: invalid SeedSequence ({type(err).__name__}: {err})"
            ) from None

    def _ref(self, node: dict, template: Any, path: str) -> Any:
        target = node.get("path")
        if not isinstance(target, str) or target not in self._done:
            raise _malformed(path, f"reference to {target!r}, which comes before it nowhere")
        return self._done[target]

    def _matching(
        self, node: dict, template: Any, part: str, names: list[str] | None, path: str
    ) -> dict[str, Any]:
        """The file's ``part`` (fields or attributes) of a node restored into
        ``template``, checked to have its class and, unless ``names`` is None, the same
        names."""
        kind = node["type"]
        if kind_needing_template(template) != kind:
            held = "nothing" if template is _NOTHING else f"a {class_name(template)}"
            held = "None" if template is None else held
            raise ValueError(
                f"{path}: the file holds {_describe(node)}, restored into the template's "
                f"{kind} at the same place, but the template holds {held}"
            )
        if node.get("class") != class_name(template):
            raise ValueError(
                f"{path}: the file holds a {node.get('class')} where the template holds a "
                f"{class_name(template)}"
            )
        values = _get(node, part, dict, path)
        if names is not None and set(values) != set(names):
            only_file = ", ".join(sorted(set(values) - set(names))) or "none"
            only_template = ", ".join(sorted(set(names) - set(values))) or "none"
            raise ValueError(
                f"{path}: the file's {node['class']} has other {part} than the template's "
                f"(only in the file: {only_file}; only in the template: {only_template})"
            )
        return values


_HANDLERS = {
    "float": _Decoder._float,
    "array": _Decoder._array,
    "scalar": _Decoder._scalar,
    "list": _Decoder._list,
    "tuple": _Decoder._tuple,
    "dict": _Decoder._dict,
    "namedtuple": _Decoder._named_tuple,
    "dataclass": _Decoder._dataclass,
    "object": _Decoder._object,
    "generator": _Decoder._generator,
    "seed_sequence": _Decoder._seed_sequence,
    "ref": _Decoder._ref,
}


def _check_fits(a: np.ndarray, template: Any, path: str) -> None:
    """An array restored where the template holds one has its dtype, its number of
    dimensions and its size in each, except where the template's is 0: a fresh run holds
    some arrays empty until data arrives (buffers packed to 0 rows, statistics sized by the
    first observation), and the byte budget of the read bounds those.

    Where the template's floats are all finite, so are the file's: a NaN in a network or
    an optimizer's moments would turn every later update into NaN without a word, while
    state that starts at ±inf (a running extremum) may hold it later too.
    """
    if not isinstance(template, (np.ndarray, np.generic, jax.Array)):
        return
    want = np.dtype(template.dtype)
    shape = tuple(template.shape)
    fits = a.ndim == len(shape) and all(t in (0, n) for n, t in zip(a.shape, shape, strict=False))
    if a.dtype != want or not fits:
        expected = "(" + ", ".join("any" if t == 0 else str(t) for t in shape)
        expected += ",)" if len(shape) == 1 else ")"
        raise ValueError(
            f"{path}: the file holds a {a.dtype} array of shape {a.shape} where the run's "
            f"state holds a {want} array of shape {expected}"
        )
    if a.dtype.kind in "fc" and not np.isfinite(a).all() and np.isfinite(template).all():
        bad = int(a.size - np.count_nonzero(np.isfinite(a)))
        raise ValueError(
            f"{path}: the file's {a.dtype} array of shape {a.shape} holds {bad} NaN or "
            "infinite values where the run's state holds finite ones"
        )


def _describe(node: Any) -> str:
    """What a skeleton node holds, for messages: its class, or the kind of data."""
    if not isinstance(node, dict):
        return f"a {type(node).__name__}"
    if isinstance(node.get("class"), str):
        return f"a {node['class']}"
    return {"generator": "a Generator", "seed_sequence": "a SeedSequence"}.get(
        node["type"], f"plain data ({node['type']})"
    )


def _get(node: dict, name: str, kind: type, path: str) -> Any:
    value = node.get(name)
    if type(value) is not kind:
        raise _malformed(path, f"{name!r} is not a {kind.__name__}")
    return value


def _malformed(path: str, what: str) -> ValueError:
    return ValueError(f"{path}: malformed state node ({what})")
