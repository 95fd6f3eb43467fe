"""Atomic file output (higsym._io): every written file has an ordinary new file's mode, under any umask."""

import os
import subprocess
import sys

import pytest

from higsym._io import TEMP_MARK, atomic_write

# every writer of the package, each in a process of its own under the umask asked for (a process's umask is
# its own: the test's process keeps its umask, and no thread of it creates a file meanwhile); a file opened
# the ordinary way beside them is the reference for the mode
_WRITERS = r'''
import sys
from pathlib import Path

from higsym import FractionalHIGS
from higsym._cache import DiskCache
from higsym._io import atomic_write
from higsym.cglp import Table
from higsym.cli import main
from higsym.tables import harmonic_table

out = Path(sys.argv[1])
with open(out / "plain.txt", "w") as fh:  # the reference: an ordinary new file
    fh.write("x")
atomic_write(out / "atomic.txt", "x")
t = harmonic_table(FractionalHIGS(0.68, 1, 1), 100.0, 5)
for ext in ("csv", "json", "tex"):
    t.write(out / f"table.{ext}")
Table("demo", ["a", "b"], [{"a": 1, "b": 0.5}]).to_csv(out / "cglp.csv")
DiskCache("modes", folder=out / "cache", enabled=True).put(("k",), 1)
status = main(["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "100", "--n-max", "5",
               "-o", str(out / "cli.csv")])
sys.exit(status)
'''


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o027, 0o640)], ids=["022", "077", "027"])
def test_every_writer_gives_the_umasks_mode(tmp_path, umask, mode):
    (tmp_path / "cache").mkdir()
    proc = subprocess.run([sys.executable, "-c", _WRITERS, str(tmp_path)], capture_output=True, text=True,
                          umask=umask, timeout=120)
    assert proc.returncode == 0, proc.stderr
    files = [p for p in tmp_path.rglob("*") if p.is_file()]
    names = {p.name for p in files}
    assert {"plain.txt", "atomic.txt", "table.csv", "table.json", "table.tex", "cglp.csv", "cli.csv"} <= names
    assert len([p for p in files if p.parent.name == "modes"]) == 1  # the disk cache's pickle
    assert not [n for n in names if TEMP_MARK in n]
    reference = (tmp_path / "plain.txt").stat().st_mode & 0o777
    assert reference == mode  # what the kernel gives a new file under this umask
    assert {p.name: p.stat().st_mode & 0o777 for p in files} == {p.name: mode for p in files}


def test_the_write_stays_atomic_a_temporary_file_beside_the_target_then_a_rename(tmp_path, monkeypatch):
    seen = []
    real = os.replace

    def replace(src, dst):
        seen.append((os.path.dirname(src), os.path.basename(src), os.stat(src).st_size))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    atomic_write(tmp_path / "h.csv", "old")
    atomic_write(tmp_path / "h.csv", "newer")
    assert (tmp_path / "h.csv").read_text() == "newer"
    assert [(d, n.startswith(f".h.csv{TEMP_MARK}"), size) for d, n, size in seen] == \
        [(str(tmp_path), True, 3), (str(tmp_path), True, 5)]  # written in full in the same folder, then renamed

    def fail(src, dst):
        raise KeyboardInterrupt  # an interrupt at the last moment

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(KeyboardInterrupt):
        atomic_write(tmp_path / "h.csv", "lost")
    assert (tmp_path / "h.csv").read_text() == "newer" and os.listdir(tmp_path) == ["h.csv"]


def test_a_planted_temporary_name_is_never_written_through(tmp_path, monkeypatch):
    """The temporary file is created exclusively: a name that exists (a file, a link) is skipped, not opened."""
    from higsym import _io

    victim = tmp_path / "victim.txt"
    victim.write_text("mine")
    names = iter(["aaaa", "aaaa", "bbbb"])
    monkeypatch.setattr(_io.secrets, "token_hex", lambda n: next(names))
    os.symlink(victim, tmp_path / f".h.csv{TEMP_MARK}aaaa")
    atomic_write(tmp_path / "h.csv", "data")
    assert victim.read_text() == "mine" and (tmp_path / "h.csv").read_text() == "data"
    assert sorted(os.listdir(tmp_path)) == sorted([f".h.csv{TEMP_MARK}aaaa", "h.csv", "victim.txt"])
