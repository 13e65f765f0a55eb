"""Plain ``.npy`` arrays read safely: the header checked before numpy allocates, never a pickle.

Shared by the NPZ reader, the HumanML3D reader and the project reader.
"""

from __future__ import annotations

import math
import tokenize
from typing import IO

import numpy as np

from ..errors import MotionFormatError
from ..limits import MAX_NPY_HEADER_BYTES
from .archive import ZIP_ERRORS

# Header layouts by format version (3 only allows UTF-8 field names): (length field bytes, reader)
HEADERS = {(1, 0): (2, np.lib.format.read_array_header_1_0), (2, 0): (4, np.lib.format.read_array_header_2_0),
           (3, 0): (4, np.lib.format.read_array_header_2_0)}


def check_npy_header(fh: IO[bytes], size: int, source: str) -> tuple[tuple[int, ...], np.dtype]:
    """The shape and dtype of an .npy stream of ``size`` bytes; refuses one that holds objects or
    declares more data than follows.

    numpy allocates what the header declares before it reads: 100 bytes declaring a
    (10**12, 22, 3) array would raise MemoryError rather than say the file is bad.
    """
    if fh.read(len(np.lib.format.MAGIC_PREFIX)) != np.lib.format.MAGIC_PREFIX:
        raise MotionFormatError(source, "not a NumPy array (no .npy header)")
    version = tuple(fh.read(2))
    if version not in HEADERS:
        raise MotionFormatError(source, f"unknown .npy format version {'.'.join(map(str, version)) or '?'}")
    width, read_header = HEADERS[version]
    # numpy reads a declared header whole before it compares its length with its own cap
    length = int.from_bytes(fh.read(width), "little")
    if length > MAX_NPY_HEADER_BYTES:
        raise MotionFormatError(source, f"the .npy header declares {length} bytes; "
                                        f"at most {MAX_NPY_HEADER_BYTES} are read")
    fh.seek(len(np.lib.format.MAGIC_PREFIX) + 2)
    try:  # a header numpy cannot read as a literal is tokenized as Python 2 wrote it: TokenError
        shape, _, dtype = read_header(fh)
    except (ValueError, SyntaxError, RecursionError, MemoryError, tokenize.TokenError, *ZIP_ERRORS) as exc:
        raise MotionFormatError(source, f"malformed .npy header ({str(exc)[:200]})") from None
    if dtype.hasobject:
        raise MotionFormatError(source, "an array of Python objects: its pickle is never loaded (unsafe)")
    if any(n < 0 for n in shape):
        raise MotionFormatError(source, f"malformed .npy header (negative shape {shape})")
    declared, present = math.prod(shape) * dtype.itemsize, size - fh.tell()
    if declared > present:
        raise MotionFormatError(source, f"the header declares a {shape} {dtype} array ({declared} bytes), "
                                        f"but only {present} bytes follow")
    return shape, dtype


def read_npy(fh: IO[bytes], size: int, source: str) -> np.ndarray:
    """The array in an .npy stream of ``size`` bytes (a file or a checked archive member)."""
    check_npy_header(fh, size, source)
    fh.seek(0)
    try:
        return np.lib.format.read_array(fh, allow_pickle=False)
    except (ValueError, *ZIP_ERRORS) as exc:
        raise MotionFormatError(source, f"cannot read the array ({str(exc)[:200]})") from None
