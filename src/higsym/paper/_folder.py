"""``higsym reproduce``'s output folder: the manifest, the cache of pure results, progress bars, the files of a step.
"""

from __future__ import annotations

import io
import json
import sys
import time
from pathlib import Path

from .._cache import DiskCache
from .._io import TEMP_MARK, atomic_write
from .._version import __version__
from ..tables import simple_table

MANIFEST = "manifest.json"


class Cache(DiskCache):
    """Pickled results of pure computations, keyed by the package's source and the arguments
    (:class:`higsym._cache.DiskCache` under ``reproduce``)."""

    def __init__(self, enabled: bool):
        super().__init__("reproduce", enabled=enabled)


def progress_bar(total: int | None, desc: str, initial: int = 0):
    """A tqdm bar on stderr (count, rate, estimate), or plain lines when tqdm is not installed."""
    try:
        from tqdm import tqdm
    except ImportError:
        return Lines(total, desc, initial)
    return tqdm(total=total, desc=f"    {desc}", initial=initial, unit="", file=sys.stderr, leave=False,
                dynamic_ncols=True, mininterval=1.0)


class Lines:
    def __init__(self, total, desc, initial):
        self.total, self.desc, self.n, self.t0 = total, desc, initial, time.perf_counter()

    def update(self, k: int = 1) -> None:
        self.n += k
        dt = time.perf_counter() - self.t0
        eta = f", about {dt / self.n * (self.total - self.n):.0f} s left" if self.total and self.n else ""
        print(f"    {self.desc}: {self.n} of {self.total or '?'}{eta}", file=sys.stderr, flush=True)

    def set_description(self, desc: str) -> None:
        self.desc = desc

    def close(self) -> None:
        pass


class Folder:
    """The output folder and its manifest: every file is listed before it is written."""

    def __init__(self, outdir: Path, options: dict, resume: bool):
        self.outdir = outdir
        self.options = options
        self.manifest = {"higsym": package_version(), "options": options, "complete": False, "steps": {}}
        prepare(outdir, options, resume, self)

    def save(self) -> None:
        atomic_write(self.outdir / MANIFEST, json.dumps(self.manifest, indent=1) + "\n")

    def path(self, step: str, name: str) -> Path:
        """``outdir/name``, listed under ``step`` in the manifest before the caller writes it."""
        files = self.manifest["steps"].setdefault(step, {"files": [], "done": False})["files"]
        if name not in files:
            files.append(name)
            self.save()
        return self.outdir / name

    def finished(self, step: str) -> bool:
        entry = self.manifest["steps"].get(step)
        return bool(entry and entry["done"] and all((self.outdir / n).is_file() for n in entry["files"]))

    def done(self, step: str, seconds: float) -> None:
        entry = self.manifest["steps"].setdefault(step, {"files": [], "done": False})
        entry.update(done=True, seconds=round(seconds, 2))
        self.save()

    def files(self, step: str) -> list[str]:
        return list(self.manifest["steps"].get(step, {}).get("files", []))


def package_version() -> str:
    return __version__


def listed(manifest: dict) -> list[str]:
    """Every file name a manifest lists (today's layout, or the earlier ``{step: [names]}``)."""
    steps = manifest.get("steps") if isinstance(manifest.get("steps"), dict) else manifest
    names = []
    for entry in steps.values():
        names += entry.get("files", []) if isinstance(entry, dict) else list(entry) if isinstance(entry, list) else []
    return [Path(str(n)).name for n in names]


def prepare(outdir: Path, options: dict | None = None, resume: bool = False, folder: Folder | None = None) -> None:
    """Create ``outdir``, or clear (or, with ``resume``, keep) what an earlier run wrote there.

    A file in the way, or a non-empty folder without the ``manifest.json`` of a run, is refused;
    only the files a manifest lists (and this package's temporary files) are ever removed, the
    manifest last, so that an interrupted clearing is still recognised.
    """
    if outdir.exists() and not outdir.is_dir():
        raise ValueError(f"--out must be a folder; {outdir} is a file")
    manifest_path = outdir / MANIFEST
    old = None
    if outdir.is_dir() and any(outdir.iterdir()):
        if not manifest_path.is_file():
            raise ValueError(f"--out folder {outdir} is not empty and was not written by higsym reproduce "
                             "(no manifest.json); choose an empty or new folder")
        try:
            old = json.loads(manifest_path.read_text())
        except (OSError, ValueError):
            raise ValueError(f"--out folder {outdir}: its manifest.json is unreadable; choose an empty or new "
                             "folder") from None
        if not isinstance(old, dict):
            raise ValueError(f"--out folder {outdir}: its manifest.json is not a reproduce manifest; choose an "
                             "empty or new folder")
    if resume and old is not None and "steps" in old:
        if old.get("options") != options:
            raise ValueError(f"--resume: {outdir} was written with other options ({old.get('options')}); run "
                             "without --resume to replace it, or repeat those options")
        keep = {step: entry for step, entry in old["steps"].items() if entry.get("done")}
    else:
        keep = {}
    if old is not None:
        kept = {n for entry in keep.values() for n in entry.get("files", [])}
        for name in listed(old):
            if name not in kept and name != MANIFEST and (outdir / name).is_file():
                (outdir / name).unlink()
        for stray in outdir.glob(f".*{TEMP_MARK}*"):  # a write killed before its rename
            stray.unlink()
    outdir.mkdir(parents=True, exist_ok=True)
    if folder is not None:
        folder.manifest["steps"] = {step: dict(entry) for step, entry in keep.items()}
        folder.save()  # before the first artefact (and the proof that the folder is writable)
    elif old is not None:
        manifest_path.unlink()


def save_figure(fig, folder: Folder, step: str, stem: str) -> list[str]:
    import matplotlib.pyplot as plt

    names = []
    try:
        for ext in ("png", "pdf"):
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, dpi=120, bbox_inches="tight")
            atomic_write(folder.path(step, f"{stem}.{ext}"), buf.getvalue())
            names.append(f"{stem}.{ext}")
    finally:
        plt.close(fig)  # also when interrupted
    return names


def write_table(folder: Folder, step: str, stem: str, columns, rows, caption: str) -> list[str]:
    for fmt, ext in (("csv", "csv"), ("latex", "tex")):
        atomic_write(folder.path(step, f"{stem}.{ext}"), simple_table(tuple(columns), rows, fmt, caption))
    return [f"{stem}.csv", f"{stem}.tex"]
