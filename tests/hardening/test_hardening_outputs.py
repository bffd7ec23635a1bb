"""Output paths that are not plain files (issue 13, item 2): symlinks, devices, ``/dev/stdout``.

An atomic write renames a complete temporary sibling over the target. That must never replace what the
target *is*: a symlink stays a symlink (its file gets the content), and a device or FIFO — ``/dev/null``,
``/dev/stdout`` — is written into, never renamed over (as root that would replace the device node).
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from _fs import leftovers

from ltlrl._io import atomic_write_text
from ltlrl.cli import main

ROOT = Path(__file__).resolve().parents[2]
TINY = str(ROOT / "verify" / "cases" / "tiny_ok")


def test_a_symlinked_output_keeps_its_link(tmp_path: Path) -> None:
    real = tmp_path / "real.json"
    real.write_text("{}")
    link = tmp_path / "cert.json"
    link.symlink_to(real.name)
    assert main(["verify", TINY, "--certificate", str(link)]) == 0
    assert link.is_symlink() and json.loads(real.read_text())["verdict"] == "certified"
    dangling = tmp_path / "d.json"
    dangling.symlink_to("made.json")  # a dangling link: the file it names is created
    assert main(["verify", TINY, "--certificate", str(dangling)]) == 0
    assert dangling.is_symlink() and (tmp_path / "made.json").is_file()
    assert leftovers(tmp_path) == []


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node needs root")
def test_a_device_is_written_into_never_replaced(tmp_path: Path) -> None:
    null = tmp_path / "null.json"
    os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # a /dev/null of our own
    assert main(["verify", TINY, "--certificate", str(null)]) == 0
    assert stat.S_ISCHR(os.lstat(null).st_mode)
    link = tmp_path / "via.json"
    link.symlink_to(null)
    atomic_write_text(link, "x")
    assert link.is_symlink() and stat.S_ISCHR(os.lstat(null).st_mode)
    assert leftovers(tmp_path) == []


def test_dev_stdout_goes_where_stdout_goes(tmp_path: Path) -> None:
    """``--certificate /dev/stdout > file``: the certificate and the printed summary both arrive whole, and
    /dev/stdout is still the link it was."""
    before = os.lstat("/dev/stdout")
    out = tmp_path / "out.txt"
    with open(out, "wb") as fh:
        proc = subprocess.run([sys.executable, "-m", "ltlrl", "verify", TINY, "--certificate", "/dev/stdout"],
                              stdout=fh, stderr=subprocess.PIPE, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    cert, end = json.JSONDecoder().raw_decode(text)
    assert cert["verdict"] == "certified" and "certified" in text[end:]
    after = os.lstat("/dev/stdout")
    assert (stat.S_IFMT(after.st_mode), after.st_ino) == (stat.S_IFMT(before.st_mode), before.st_ino)


def test_a_fifo_is_written_into(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    reader = subprocess.Popen(["cat", str(fifo)], stdout=subprocess.PIPE)
    assert main(["verify", TINY, "--certificate", str(fifo)]) == 0
    data, _ = reader.communicate(timeout=60)
    assert json.loads(data)["verdict"] == "certified"
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert leftovers(tmp_path) == []


def test_a_symlinked_run_directory_keeps_its_link(tmp_path: Path) -> None:
    """``--out LINK`` (to an empty folder, or dangling): the run directory is assembled where the link
    points and the link stays (the rename onto the link itself failed with a wrong reason)."""
    scenario = str(ROOT / "examples" / "reach_avoid_3x3.toml")
    (tmp_path / "empty").mkdir()
    for name, target in (("to-empty", "empty"), ("dangling", "later")):
        link = tmp_path / name
        link.symlink_to(target)
        assert main(["plan", scenario, "--out", str(link)]) == 0
        assert link.is_symlink() and (tmp_path / target / "policy.json").is_file()
        assert main(["plan", scenario, "--out", str(link)]) == 2  # not empty now, without --force
        assert main(["plan", scenario, "--out", str(link), "--force"]) == 0
        assert link.is_symlink() and main(["verify", str(link)]) == 0
    assert leftovers(tmp_path) == []
