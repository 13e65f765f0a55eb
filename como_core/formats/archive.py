"""ZIP archives (NPZ files, ``.como`` projects) opened with their sizes checked before any read.

A ZIP member's central-directory entry states its uncompressed size, and ``zipfile`` never
hands back more than that (it stops decompressing there and checks the CRC), so checking the
stated sizes bounds the memory any read can take: a 5 MB member that inflates to 5 GB is
refused here, not after minutes of inflating.
"""

from __future__ import annotations

import lzma
import zipfile
import zlib
from pathlib import Path

from ..errors import MotionFormatError
from ..limits import MAX_ARCHIVE_BYTES, MAX_MEMBER_BYTES, MAX_MEMBERS, MiB

# Methods zipfile can inflate; any other raises NotImplementedError on open.
METHODS = {zipfile.ZIP_STORED: "stored", zipfile.ZIP_DEFLATED: "deflate", zipfile.ZIP_BZIP2: "bzip2",
           zipfile.ZIP_LZMA: "lzma"}
# What reading a damaged member raises, besides ValueError.
ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, lzma.LZMAError, EOFError, NotImplementedError, OSError)


def open_archive(path: str | Path, source: str, what: str = "a ZIP archive",
                 member_cap: int = MAX_MEMBER_BYTES, total_cap: int = MAX_ARCHIVE_BYTES) -> zipfile.ZipFile:
    """The archive at ``path``, every member checked for encryption, method and size."""
    try:
        archive = zipfile.ZipFile(path)
    except (*ZIP_ERRORS, ValueError) as exc:   # NotImplementedError: "zip file version 25.5"
        raise MotionFormatError(source, f"not {what} ({exc})") from None
    try:
        check_members(archive, source, member_cap, total_cap)
    except MotionFormatError:
        archive.close()
        raise
    return archive


def check_members(archive: zipfile.ZipFile, source: str, member_cap: int, total_cap: int) -> None:
    infos = archive.infolist()
    if len(infos) > MAX_MEMBERS:
        raise MotionFormatError(source, f"{len(infos)} members; at most {MAX_MEMBERS} are read")
    if archive.fp is None:      # a closed archive: nothing to check against
        raise ValueError("check_members needs an open archive")
    total, size = 0, archive.fp.seek(0, 2)
    for info in infos:
        where = f"{source} [{info.filename[:80]}]"
        if info.flag_bits & 0x1:
            raise MotionFormatError(where, "the member is encrypted (password-protected ZIPs are not read)")
        if info.compress_type not in METHODS:
            raise MotionFormatError(where, f"unknown compression method {info.compress_type} "
                                           f"(read: {', '.join(METHODS.values())})")
        if info.header_offset + info.compress_size > size:   # a read would allocate what it states
            raise MotionFormatError(where, f"states {info.compress_size} compressed bytes at offset "
                                           f"{info.header_offset}, beyond the file's {size} bytes")
        if info.file_size > member_cap:
            raise MotionFormatError(where, f"uncompressed it is {info.file_size / MiB:.0f} MiB; "
                                           f"at most {member_cap // MiB} MiB per member are read")
        total += info.file_size
    if total > total_cap:
        raise MotionFormatError(source, f"uncompressed the members hold {total / MiB:.0f} MiB; "
                                        f"at most {total_cap // MiB} MiB are read")


def read_member(archive: zipfile.ZipFile, name: str, source: str) -> bytes:
    """A checked archive's member, its read errors (CRC, truncation) as MotionFormatError."""
    try:
        return archive.read(name)
    except (*ZIP_ERRORS, RuntimeError, ValueError) as exc:   # RuntimeError: zipfile's own checks
        raise MotionFormatError(f"{source} [{name}]", f"cannot read the member ({exc})") from None
