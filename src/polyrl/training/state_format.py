"""The pickle-free format of a checkpoint's state tree: standard JSON plus numpy arrays.

``polyrl.training.state_encoding.encode(tree)`` splits a state tree into a *skeleton*,
standard JSON (no NaN) that describes its structure and holds its scalars, and a dict of
numpy arrays holding its array data. ``polyrl.training.state_decoding.decode(skeleton,
arrays, template)`` rebuilds the tree. Nothing in a skeleton names a class to import or
call: an object is restored into the *template*'s object at the same place in the tree (a
freshly built state of the same run), whose class must have the same name, and the file
supplies only the values of its attributes. A planted file can therefore give wrong
numbers at worst, never run code.

What a tree may hold, and how each node is stored and restored:

    None, bool, int, str, float   JSON values; nan and +-inf as {"type": "float", ...}
    list, tuple, dict (str keys)  JSON lists and objects, restored from the file alone
    numpy array (bool, numeric)   an entry of ``arrays``; a jax array is stored the same
                                  way and comes back as a numpy array (device_put it)
    numpy scalar                  a 0-d entry of ``arrays``; back as the same numpy scalar
    numpy Generator               its bit generator's name, state and seed sequence;
                                  rebuilt only on one of ``BIT_GENERATORS``
    numpy SeedSequence            entropy, spawn key, pool size, children spawned
    NamedTuple                    its fields; rebuilt as the template's type
    frozen dataclass (flax        its fields; ``dataclasses.replace`` on the template's
      struct.dataclass too)       instance. Static fields (``pytree_node=False``) are the
                                  template's, checked equal to the file's
    other objects with __dict__   ``vars(obj)``; the template's object at the same place
                                  gets exactly these attributes

Plain data (the first four rows, Generators and SeedSequences) decodes from the file
alone, so a list that grew since the template was built (recorded blocks, returns) comes
back whole; NamedTuples, dataclasses and objects need the template's, and a None in the
file stays None. Anything else (a function, an object array, a set, ...) is refused by
``encode`` with the path of the node in the tree, such as ``state.explorers.chain._foo``.

A mutable node (one of ``SHARED_KINDS``) reached a second time is stored as a reference
to the first place, so aliases, such as one Generator shared by a strategy and its chain,
survive the round trip as they do with pickle; a cycle is refused.

This module holds what both directions share: the node kinds, the names paths start
from, and how a Python value is classified.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
from typing import Any

import jax
import numpy as np

ROOT = "state"  # the name paths in messages start from

# The bit generators a Generator may be rebuilt on, by the name a skeleton gives; the
# file's name only picks from this table.
BIT_GENERATORS: dict[str, type[np.random.BitGenerator]] = {
    "MT19937": np.random.MT19937,
    "PCG64": np.random.PCG64,
    "PCG64DXSM": np.random.PCG64DXSM,
    "Philox": np.random.Philox,
    "SFC64": np.random.SFC64,
}

# Array kinds np.load reads with allow_pickle=False: bool, signed, unsigned, float, complex.
ARRAY_KINDS = "biufc"
NON_FINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
# Kinds of node that are mutable, so a second reach of one is an alias.
SHARED_KINDS = ("array", "list", "dict", "object", "generator", "seed_sequence")


def child_path(path: str, name: str) -> str:
    """The path of ``path``'s attribute, field or key ``name``, as messages give it."""
    return f"{path}.{name}" if name.isidentifier() else f"{path}[{name!r}]"


def bit_generator_path(path: str, name: str) -> str:
    """The path of part ``name`` of the bit generator of the Generator at ``path``."""
    return child_path(child_path(path, "bit_generator"), name)


def class_name(x: Any) -> str:
    """``x``'s class as a skeleton names it: module and qualified name (bare for builtins)."""
    t = type(x)
    return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"


def is_named_tuple(x: Any) -> bool:
    return isinstance(x, tuple) and hasattr(type(x), "_fields")


def is_frozen_dataclass(x: Any) -> bool:
    return (
        dataclasses.is_dataclass(x)
        and not isinstance(x, type)
        and type(x).__dataclass_params__.frozen
    )


# Instances of these have a __dict__ at times (subclasses) but are not plain objects: their
# contents are not in their vars().
_NOT_PLAIN = (
    dict, list, tuple, set, frozenset, str, bytes, bytearray, int, float, complex,
    np.ndarray, np.generic, np.random.Generator, np.random.SeedSequence, jax.Array,
    type, types.ModuleType, enum.Enum,
)  # fmt: skip


def is_plain_object(x: Any) -> bool:
    return hasattr(x, "__dict__") and not callable(x) and not isinstance(x, _NOT_PLAIN)


def kind_needing_template(x: Any) -> str | None:
    """The node kind a template node restores into, for those restored into the template."""
    if is_named_tuple(x):
        return "namedtuple"
    if is_frozen_dataclass(x):
        return "dataclass"
    if is_plain_object(x):
        return "object"
    return None
