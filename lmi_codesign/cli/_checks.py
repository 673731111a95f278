"""Checks shared by the sub-commands, run before any work (executors, output folders).

Each raises :class:`~lmi_codesign.errors.InputFormatError` with the command and the option in
its message, which the program prints as one line ``lmi-codesign CMD: bad input: ...`` with exit
status 2. Imports of the package happen inside the functions (``--help`` loads no numerics).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["check_executor", "check_out_folder"]


def _prefix(command: str) -> str:
    return f"{command}: " if command else ""


def check_executor(command: str, text: str) -> None:
    """A known executor name, or a scheduler address that is well formed and answers now.

    A Dask address is reached with a short connection timeout
    (:data:`lmi_codesign.parallel.SCHEDULER_CONNECT_TIMEOUT`), so that a wrong or unreachable
    address is reported in seconds, before any model is built.
    """
    from ..errors import InputFormatError
    from ..parallel import check_scheduler_reachable, resolve_executor

    try:
        spec = resolve_executor(text)
        if spec.kind == "dask" and spec.address:
            check_scheduler_reachable(spec.address)
    except InputFormatError as exc:
        why = str(exc).removeprefix("executor: ")
        raise InputFormatError(f"{_prefix(command)}--executor: {why}") from None


def _probe(folder: Path) -> str | None:
    """Create ``folder`` (and its missing parents) and a temporary file in it, then remove what
    was created; returns None when that worked, else the reason. A real attempt, not a
    permission test: it also catches read-only file systems, /proc, and root's own limits."""
    import tempfile

    created = []
    p = folder
    while not p.exists():
        created.append(p)
        p = p.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
        return None
    except OSError as exc:
        return f"{type(exc).__name__}: {exc.strerror or exc}"
    finally:
        for c in created:                       # deepest first: leave nothing behind
            try:
                c.rmdir()
            except OSError:
                pass


def check_out_folder(command: str, option: str, path: str) -> None:
    """``path`` is, or can be created as, a folder this process can write into.

    Refused: a path that is a file, one under a file, or one where creating the folder or a
    file in it fails. What the check created is removed again (the command creates the folder
    when it writes).
    """
    from ..errors import InputFormatError

    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputFormatError(f"{_prefix(command)}{option} {path}: exists and is not a folder")
    parent = out.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputFormatError(f"{_prefix(command)}{option} {path}: {str(parent)!r} is a file, "
                               "not a folder")
    why = _probe(out)
    if why is not None:
        raise InputFormatError(f"{_prefix(command)}{option} {path}: cannot write there ({why})")
