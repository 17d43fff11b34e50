"""Safe unpacking of FMU archives (FMI 2.0 and 3.0, ours and other tools').

Every FMU archive tribosim loads is unpacked by :class:`UnpackedFmu`, never by
``zipfile.extractall`` or ``fmpy.extract``:

- into a private temporary folder (``mkdtemp``, mode 0700), removed by :meth:`UnpackedFmu.close`,
  on leaving a ``with`` block, when the object is garbage-collected, at interpreter exit, and at
  once when unpacking or reading the model description fails;
- entries with an absolute path, a drive letter, a backslash or a ``..`` component, symbolic
  links and other non-regular files (the Unix mode in ``external_attr``), and repeated names are
  refused before anything is written;
- the size limits (``max_bytes`` of uncompressed data in all, ``max_entries`` entries) are checked
  on the central directory before anything is written, and the bytes actually decompressed are
  counted against ``max_bytes`` again; an entry whose header understates its size is cut at the
  size it declares (zipfile reads no further) and refused when its CRC-32 then fails;
- a file that is not a ZIP archive or is truncated, a missing or unparsable
  ``modelDescription.xml`` and a missing binary for this platform raise :class:`ArchiveError`
  naming the archive (and the entry).
"""

from __future__ import annotations

import lzma
import os
import shutil
import stat
import tempfile
import weakref
import zipfile
import zlib
from pathlib import Path

from ..contract import ComponentError

MAX_BYTES = 256 * 2**20  # uncompressed size of all entries together (B)
MAX_ENTRIES = 10_000  # entries in one archive
_CHUNK = 2**20  # bytes decompressed per read (B)
# What a damaged archive raises while it is read (zlib/lzma: corrupt streams, EOFError: truncated
# data, NotImplementedError: unknown compression, RuntimeError: encrypted entry).
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, lzma.LZMAError, EOFError, NotImplementedError,
                RuntimeError, ValueError, OSError)


class ArchiveError(ComponentError):
    """An FMU archive is refused or cannot be read; the message names the file."""


class UnpackedFmu:
    """One FMU archive unpacked into a private temporary folder, with its model description.

    path: the ``.fmu`` file. max_bytes (B) and max_entries: the size limits. Attributes: ``path``,
    ``root`` (the folder), ``md`` (fmpy's ModelDescription). Use as a context manager or call
    :meth:`close`; the folder is removed at the latest when the object is collected or at exit.
    """

    def __init__(self, path: str | os.PathLike, *, max_bytes: int = MAX_BYTES,
                 max_entries: int = MAX_ENTRIES):
        self.path = Path(path)
        self.root = Path(tempfile.mkdtemp(prefix="tribosim-fmu-"))
        self._remove = weakref.finalize(self, shutil.rmtree, str(self.root), ignore_errors=True)
        try:
            _extract(self.path, self.root, int(max_bytes), int(max_entries))
            self.md = self._read_description()
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Remove the unpacked folder (again: nothing happens)."""
        self._remove()

    @property
    def closed(self) -> bool:
        return not self._remove.alive

    def __enter__(self) -> "UnpackedFmu":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def error(self, what: str) -> ArchiveError:
        return ArchiveError(f"FMU archive {self.path}: {what}")

    def _read_description(self):
        from fmpy import read_model_description
        from fmpy.model_description import ValidationError

        if not (self.root / "modelDescription.xml").is_file():
            raise self.error("has no modelDescription.xml")
        try:
            return read_model_description(str(self.root))
        except ValidationError as exc:
            raise self.error("modelDescription.xml does not follow the FMI schema: "
                             + "; ".join(exc.problems[:3])) from None
        except Exception as exc:  # fmpy and lxml raise many types (plain Exception included)
            raise self.error(f"modelDescription.xml cannot be read: {exc}") from None

    def library(self, model_identifier: str, fmi3: bool) -> Path:
        """The path of the binary for this platform; ArchiveError if the archive has none."""
        import fmpy

        if not model_identifier or any(c in model_identifier for c in "/\\:") \
                or model_identifier in (".", ".."):
            raise self.error(f"modelIdentifier {model_identifier!r} is not a file name")
        platform = fmpy.platform_tuple if fmi3 else fmpy.platform
        name = f"{model_identifier}{fmpy.sharedLibraryExtension}"
        lib = self.root / "binaries" / platform / name
        if not lib.is_file():
            binaries = self.root / "binaries"
            found = sorted(f"{p.parent.name}/{p.name}" for p in binaries.glob("*/*")
                           if p.is_file()) if binaries.is_dir() else []
            raise self.error(f"has no binary for this platform (binaries/{platform}/{name}); "
                             f"binaries in the archive: {', '.join(found) or 'none'}")
        return lib


def _extract(path: Path, root: Path, max_bytes: int, max_entries: int) -> None:
    """Check every entry of the archive ``path`` on its central directory, then unpack it into
    ``root`` counting the bytes decompressed."""
    def refuse(what: str) -> ArchiveError:
        return ArchiveError(f"FMU archive {path}: {what}")

    try:
        zf = zipfile.ZipFile(path)
    except _READ_ERRORS as exc:
        raise refuse(f"not a readable ZIP archive ({exc})") from None
    with zf:
        infos = zf.infolist()
        if len(infos) > max_entries:
            raise refuse(f"{len(infos)} entries, more than the limit of {max_entries}")
        declared = sum(info.file_size for info in infos)
        if declared > max_bytes:
            raise refuse(f"{declared} bytes uncompressed, more than the limit of {max_bytes} "
                         "bytes (a ZIP bomb?)")
        seen = set()
        for info in infos:
            _check_entry(info, refuse)
            if info.filename in seen:
                raise refuse(f"entry {info.filename!r} appears twice")
            seen.add(info.filename)
        total = 0
        for info in infos:
            target = root.joinpath(*info.filename.split("/"))
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                with zf.open(info) as src, open(target, "xb") as dst:
                    while chunk := src.read(_CHUNK):
                        total += len(chunk)
                        if total > max_bytes:
                            raise refuse(f"more than {max_bytes} bytes decompressed (the limit)")
                        dst.write(chunk)
            except ArchiveError:
                raise  # the limit above (ComponentError is a RuntimeError)
            except _READ_ERRORS as exc:
                raise refuse(f"entry {info.filename!r} cannot be unpacked ({exc})") from None


def _check_entry(info: zipfile.ZipInfo, refuse) -> None:
    name = info.filename
    if "\\" in name:
        raise refuse(f"entry {name!r} has a backslash (FMI archives use '/')")
    if name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        raise refuse(f"entry {name!r} has an absolute path")
    if ".." in name.split("/"):
        raise refuse(f"entry {name!r} has a '..' component (it would land outside the FMU)")
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        raise refuse(f"entry {name!r} is a symbolic link")
    if stat.S_IFMT(mode) and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise refuse(f"entry {name!r} is not a regular file or folder (mode {oct(mode)})")
