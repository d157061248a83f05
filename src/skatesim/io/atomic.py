"""Atomic, safe file output.

A reader of an output folder never sees a half-written file: files are written
to a temporary name in the same directory and moved into place with
:func:`os.replace` (atomic on POSIX and Windows within one file system).

An output folder is checked before anything is written
(:func:`check_output_dir`): it must not be a file, nor lie under a file, it
must be writable, and the write must not replace an input file (``skatesim
glide glide.csv --out .`` would otherwise overwrite its own input with
``glide.csv`` results). Inputs are given per call (``inputs=``) or for a whole
command with :func:`protect_inputs`. Every problem is one
:class:`~skatesim.errors.OutputError` line, and a refused or failed write
leaves the file system as it was.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from skatesim.errors import OutputError

__all__ = ["write_text_atomic", "write_bytes_atomic", "atomic_output_dir", "check_output_dir",
           "protect_inputs"]

# Input files no output may replace, for the duration of a `protect_inputs` block.
_PROTECTED: contextvars.ContextVar[tuple[str, ...]] = contextvars.ContextVar(
    "skatesim_protected_inputs", default=())
# Errors of the file system that mean "this output location cannot be used".
_OUTPUT_OS_ERRORS = (FileExistsError, PermissionError, NotADirectoryError, IsADirectoryError)


def _real(p: str | os.PathLike) -> str:
    return os.path.normcase(os.path.realpath(os.fspath(p)))


def _expand_inputs(inputs: Iterable) -> dict[str, Path]:
    """Real path -> given path of every input file, with a native trial's sidecar (NAME.json)."""
    out: dict[str, Path] = {}
    for p in inputs:
        if p is None:
            continue
        p = Path(p)
        cands = [p]
        if p.suffix.lower() == ".csv":
            cands.append(p.with_suffix(".json"))
        elif p.suffix.lower() == ".json":
            cands.append(p.with_suffix(".csv"))
        for c in cands:
            if c.is_file():
                out.setdefault(_real(c), c)
    return out


def _all_inputs(inputs: Iterable) -> dict[str, Path]:
    found = _expand_inputs(_PROTECTED.get())
    found.update(_expand_inputs(inputs))
    return found


@contextlib.contextmanager
def protect_inputs(paths: Iterable[str | os.PathLike]) -> Iterator[None]:
    """Within the block, no :func:`atomic_output_dir` may replace one of `paths`.

    A native trial's sidecar is protected with its CSV. Blocks nest (the
    paths add up); the protection is per thread / task (a context variable).

    Parameters
    ----------
    paths : iterable of path-like
        The input files of a command (files that do not exist are ignored).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> base = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (base / "results.csv").write_text("input")
    >>> with protect_inputs([base / "results.csv"]):
    ...     try:
    ...         with atomic_output_dir(base) as d:
    ...             _ = (d / "results.csv").write_text("new")
    ...     except OSError as exc:
    ...         print(type(exc).__name__)
    OutputError
    >>> (base / "results.csv").read_text()
    'input'
    """
    token = _PROTECTED.set(_PROTECTED.get() + tuple(os.fspath(p) for p in paths if p is not None))
    try:
        yield
    finally:
        _PROTECTED.reset(token)


def _existing_ancestor(path: Path) -> Path:
    p = path
    while True:
        if p.exists() or p.is_symlink():
            return p
        if p.parent == p:
            return p
        p = p.parent


def check_output_dir(out: str | os.PathLike, *, inputs: Iterable = ()) -> Path:
    """Refuse an output folder that cannot be used, before any work is done.

    Parameters
    ----------
    out : path-like
        The output folder (created later if missing).
    inputs : iterable of path-like
        Input files of the run (added to those of an enclosing :func:`protect_inputs`).

    Returns
    -------
    Path
        `out`.

    Raises
    ------
    OutputError
        `out` is an input file, is a file, lies under a file, or is not
        writable (nor, when missing, is the folder it would be created in).
        Whether a write would replace an input inside `out` is known only when
        its file names are: :func:`atomic_output_dir` checks that before moving
        anything.
    """
    out = Path(out)
    protected = _all_inputs(inputs)
    if _real(out) in protected:
        raise OutputError(
            f"output folder {out} is an input file of this run; give a folder for the results "
            "(e.g. --out results)"
        )
    if out.exists() and not out.is_dir():
        raise OutputError(
            f"output folder {out} is an existing file, not a folder; give a folder path "
            "(it is created if missing)"
        )
    base = _existing_ancestor(out)
    if not base.is_dir():
        raise OutputError(
            f"output folder {out} cannot be created: {base} is a file, not a folder; "
            "give a path whose parents are folders"
        )
    if not os.access(base, os.W_OK | os.X_OK):
        what = (f"output folder {out}" if base == out
                else f"folder {base}, where output folder {out} would be created,")
        raise OutputError(
            f"{what} is not writable; choose another output folder or fix its permissions"
        )
    return out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write `data` to `path` atomically (temp file in the same folder, then os.replace).

    Parameters
    ----------
    path : path-like
        Destination file. Its folder must exist.
    data : bytes
        Content.

    Returns
    -------
    Path
        The destination path.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp creates 0600 files; give results the usual umask-based mode.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def write_text_atomic(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write `text` to `path` atomically; see :func:`write_bytes_atomic`.

    Newlines are written as given (no platform translation).
    """
    return write_bytes_atomic(path, text.encode(encoding))


def _refuse_replacing(out: Path, stage: Path, protected: dict[str, Path]) -> list[tuple[Path, Path]]:
    """The (staged, target) moves, after checking none replaces an input or clashes with a file."""
    moves = []
    for item in sorted(stage.rglob("*")):
        rel = item.relative_to(stage)
        target = out / rel
        if item.is_dir():
            if target.exists() and not target.is_dir():
                raise OutputError(
                    f"output folder {out}: {rel} must be a folder but {target} is a file; "
                    "move that file away or choose another output folder"
                )
            continue
        if target.is_dir():
            raise OutputError(
                f"output folder {out}: cannot write {rel}: {target} is a folder; "
                "move it away or choose another output folder"
            )
        if (target.exists() or target.is_symlink()) and _real(target) in protected:
            raise OutputError(
                f"output folder {out}: writing {rel} would overwrite the input file "
                f"{protected[_real(target)]}; choose another output folder (or rename the input)"
            )
        moves.append((item, target))
    return moves


@contextlib.contextmanager
def atomic_output_dir(out: str | os.PathLike, *, inputs: Iterable = ()) -> Iterator[Path]:
    """Context manager giving a staging folder whose files land in `out` on success.

    `out` is first checked with :func:`check_output_dir`. A fresh temporary
    folder is created beside `out` (same parent, so the moves are renames).
    When the block exits normally every file in it (sub-folders included) is
    moved into `out` (created if needed; files with the same name are
    replaced with :func:`os.replace`, other files in `out` are kept) and the
    staging folder is removed; before anything moves, a file that would
    replace an input (`inputs`, or those of an enclosing
    :func:`protect_inputs`) stops the write. If the block raises or the write
    is refused, the staging folder is deleted and `out` is left exactly as it
    was (not created if it did not exist, nor any missing parent folder).

    Parameters
    ----------
    out : path-like
        Final output folder.
    inputs : iterable of path-like
        Input files that must not be replaced (a native CSV's sidecar included).

    Yields
    ------
    Path
        The staging folder to write into.

    Raises
    ------
    OutputError
        The folder cannot be used (see :func:`check_output_dir`), a file would
        replace an input, or the file system refused a write
        (``FileExistsError``, ``PermissionError``, ``NotADirectoryError``,
        ``IsADirectoryError`` are turned into this one-line error).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> base = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_output_dir(base / "run1") as d:
    ...     _ = (d / "summary.json").write_text("{}")
    >>> sorted(p.name for p in (base / "run1").iterdir())
    ['summary.json']
    """
    out = check_output_dir(out, inputs=inputs)
    protected = _all_inputs(inputs)
    parent = out.parent
    # Remember which ancestors we create, so that a failure leaves no trace.
    created = []
    p = parent
    while not p.exists():
        created.append(p)
        p = p.parent

    def undo() -> None:
        for d in created:  # innermost first
            with contextlib.suppress(OSError):
                d.rmdir()

    try:
        parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=parent))
    except _OUTPUT_OS_ERRORS as exc:
        undo()
        raise OutputError(f"output folder {out} cannot be created ({exc.strerror or exc}); "
                          "choose another output folder") from None
    made_out = False
    try:
        try:
            yield stage
            moves = _refuse_replacing(out, stage, protected)
        except BaseException as exc:
            shutil.rmtree(stage, ignore_errors=True)
            undo()
            if isinstance(exc, _OUTPUT_OS_ERRORS):
                raise OutputError(f"output folder {out}: cannot write ({exc.strerror or exc}: "
                                  f"{exc.filename}); choose another output folder") from None
            raise
        try:
            if not out.exists():
                out.mkdir()
                made_out = True
            for item in sorted(stage.rglob("*")):
                if item.is_dir():
                    (out / item.relative_to(stage)).mkdir(parents=True, exist_ok=True)
            for item, target in moves:
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(item, target)
        except _OUTPUT_OS_ERRORS as exc:
            if made_out:
                shutil.rmtree(out, ignore_errors=True)
                undo()
            raise OutputError(f"output folder {out}: cannot write ({exc.strerror or exc}: "
                              f"{exc.filename}); choose another output folder") from None
    finally:
        shutil.rmtree(stage, ignore_errors=True)
