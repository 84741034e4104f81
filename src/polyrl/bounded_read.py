"""Reading zip archives (a checkpoint's .npz, exploration parts, SB3's model.zip) within
a byte budget that the reader states.

A zip member's size is declared in the archive's directory, and deflate shrinks runs of
zeros about a thousandfold, so a file of a few megabytes can declare gigabytes. Every
archive polyrl reads is checked here before any member is decompressed: each member's
name against the names the reader takes, and the declared sizes against the reader's
budget. ``zipfile`` stops a member's decompression at its declared size, so a member
that declares less than it holds cannot exceed the budget either (its CRC check fails).
A refusal is a ``ValueError`` of one line naming the file and the member.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

MiB = 1 << 20
_NPY_KINDS = "biuf"  # bool and numeric arrays; object arrays would need pickle


def check_archive(
    path: str | Path,
    max_bytes: int,
    caps: Mapping[str, int] | None = None,
    allowed: Callable[[str], bool] = lambda name: True,
) -> list[zipfile.ZipInfo]:
    """The members of the zip archive at ``path``, checked before any is decompressed.

    Args:
        path: the archive.
        max_bytes: what the members not named in ``caps`` may declare together, in bytes.
        caps: member name -> the most bytes that member may declare (counted apart from
            ``max_bytes``), for metadata whose size does not follow the arrays'.
        allowed: whether a member of that name may be in the archive at all.

    Raises:
        ValueError: naming the file and the member, for a name that ``allowed`` refuses,
            a name given twice, or a declared size over its cap or over ``max_bytes``.
        OSError: where the file cannot be opened.
    """
    caps = dict(caps or {})
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except zipfile.BadZipFile as err:
        raise ValueError(f"{str(path)!r} is not a zip archive ({err})") from None
    seen: set[str] = set()
    total = 0
    for info in members:
        name = info.filename
        if name in seen or not allowed(name):
            what = "twice" if name in seen else "which this file never holds"
            raise ValueError(f"{str(path)!r} has a member {name!r} {what}; it is not read")
        seen.add(name)
        if name in caps:
            if info.file_size > caps[name]:
                raise ValueError(_too_large(path, name, info.file_size, caps[name]))
            continue
        total += info.file_size
        if total > max_bytes:
            raise ValueError(_too_large(path, name, total, max_bytes, together=True))
    return members


def npz_headers(
    path: str | Path, max_bytes: int, caps: Mapping[str, int] | None = None
) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Each array's (shape, dtype) in the .npz at ``path``, by name (without ``.npy``), read
    from the members' headers alone: nothing past a header is decompressed.

    Each member must be a ``.npy`` whose header declares a bool or numeric dtype and a
    shape whose size is the member's declared size, and the members must declare at most
    ``max_bytes`` together; ``caps`` (by array name) bounds members apart from that total,
    as ``check_archive`` does.

    Raises:
        ValueError: one line naming the file and the member, for anything else.
        OSError: where the file cannot be opened.
    """
    member_caps = {f"{name}.npy": cap for name, cap in (caps or {}).items()}
    members = check_archive(path, max_bytes, member_caps, lambda n: n.endswith(".npy"))
    headers = {}
    with zipfile.ZipFile(path) as archive:
        for info in members:
            with archive.open(info) as stream:
                headers[info.filename[: -len(".npy")]] = _npy_header(path, info, stream)
    return headers


def read_npz(
    path: str | Path, max_bytes: int, caps: Mapping[str, int] | None = None
) -> dict[str, np.ndarray]:
    """Every array of the .npz at ``path`` (by name, without ``.npy``), read without pickle
    once ``npz_headers`` has checked every member.

    Raises:
        ValueError: one line naming the file and the member, where ``npz_headers`` refuses
            the file or a member cannot be read.
        OSError: where the file cannot be opened.
    """
    names = npz_headers(path, max_bytes, caps)
    arrays: dict[str, np.ndarray] = {}
    with zipfile.ZipFile(path) as archive:
        for name in names:
            with archive.open(f"{name}.npy") as stream:
                arrays[name] = np.lib.format.read_array(stream, allow_pickle=False)
    return arrays


def _npy_header(
    path: str | Path, info: zipfile.ZipInfo, stream: Any
) -> tuple[tuple[int, ...], np.dtype]:
    """The member's (shape, dtype), checked: a bool or numeric array of its declared size."""
    name = info.filename
    try:
        version = np.lib.format.read_magic(stream)
        read_header = {
            (1, 0): np.lib.format.read_array_header_1_0,
            (2, 0): np.lib.format.read_array_header_2_0,
        }.get(version)
        if read_header is None:
            raise ValueError(f"npy format version {version}")
        shape, _, dtype = read_header(stream)
    except ValueError as err:
        raise ValueError(f"{str(path)!r}: member {name!r} is not a .npy array ({err})") from None
    if dtype.kind not in _NPY_KINDS or dtype.hasobject:
        raise ValueError(f"{str(path)!r}: member {name!r} holds {dtype} data, not bool or numeric")
    data_bytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    header_bytes = stream.tell()
    if header_bytes + data_bytes != info.file_size:
        raise ValueError(
            f"{str(path)!r}: member {name!r} declares {info.file_size} bytes, but its "
            f"header's {dtype} array of shape {tuple(shape)} takes {header_bytes + data_bytes}"
        )
    return tuple(shape), dtype


def _too_large(path: str | Path, name: str, size: int, cap: int, together: bool = False) -> str:
    what = (
        f"member {name!r} brings what its members declare to"
        if together
        else f"member {name!r} declares"
    )
    return (
        f"{str(path)!r}: {what} {_mib(size)} uncompressed, over the {_mib(cap)} this file "
        "can hold; it is not read"
    )


def _mib(n: int) -> str:
    return f"{n / MiB:,.1f} MiB"
