"""Which submissions a run grades: discovery in the submissions folder, and sharding."""
import hashlib
from pathlib import Path

from .options import UsageError


def submissions_in(folder):
    """``{student: path}`` of the notebooks in `folder` (the file stem is the student id)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"no such folder: {folder}")
    return {p.stem: p for p in sorted(folder.glob("*.ipynb")) if not p.name.startswith(".")}


def shard(files, spec):
    """The students of share K of N (``spec = "K/N"``; None: everyone)."""
    if not spec:
        return files
    try:
        k, n = (int(x) for x in spec.split("/"))
        assert 1 <= k <= n
    except (ValueError, AssertionError):
        raise UsageError(f"--shard takes K/N with 1 <= K <= N, not {spec!r}") from None
    def share(student):
        return int(hashlib.sha256(student.encode()).hexdigest(), 16) % n + 1
    return {s: p for s, p in files.items() if share(s) == k}


