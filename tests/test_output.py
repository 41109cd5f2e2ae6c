"""Output folders: written whole or not at all, one writer at a time, one-line errors for a path
that cannot be a folder. The interrupted run and the second writer are real ``pma-gym reproduce``
processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from pma_gym.output import atomic_output_dir, plural

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _siblings(out: Path) -> list[str]:
    """Everything beside ``out`` that the helper may create (temporary folders, lock)."""
    return sorted(p.name for p in out.parent.iterdir() if p.name != out.name)


def _old_folder(out: Path, marker: str = "report.md") -> dict[str, str]:
    out.mkdir()
    files = {marker: "old complete report", "exp_2.png": "old figure"}
    for name, text in files.items():
        (out / name).write_text(text)
    return files


def test_plural():
    assert (plural(1, "run"), plural(0, "run"), plural(19, "run")) == ("1 run", "0 runs", "19 runs")


def test_complete_block_replaces_the_old_output_and_keeps_other_files(tmp_path):
    out = tmp_path / "out"
    _old_folder(out)
    (out / "README.md").write_text("hand-written")  # not the command's: carried over
    with atomic_output_dir(out, "report.md", owned=("exp_*.png",)) as tmp:
        assert tmp.parent == out.parent and tmp != out and (out / "exp_2.png").exists()
        (tmp / "report.md").write_text("new")
    # the old figure went with the old output (this run wrote none)
    assert {p.name: p.read_text() for p in out.iterdir()} == {"report.md": "new", "README.md": "hand-written"}
    assert _siblings(out) == []  # no temporary folder, no lock file


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_failed_block_leaves_the_old_folder_intact(tmp_path, exc):
    out = tmp_path / "out"
    files = _old_folder(out)
    with pytest.raises(type(exc)), atomic_output_dir(out, "report.md") as tmp:
        (tmp / "report.md").write_text("half")
        raise exc
    assert {p.name: p.read_text() for p in out.iterdir()} == files
    assert _siblings(out) == []


def test_failed_block_without_an_old_folder_leaves_nothing(tmp_path):
    out = tmp_path / "new" / "out"
    with pytest.raises(RuntimeError), atomic_output_dir(out, "report.md"):
        raise RuntimeError
    assert not out.exists() and _siblings(out) == []


def test_paths_that_cannot_be_the_folder_give_one_line(tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        atomic_output_dir(tmp_path / "afile", "report.md").__enter__()
    with pytest.raises(ValueError, match=r"afile.* is a file, not a folder"):
        atomic_output_dir(tmp_path / "afile" / "sub", "report.md").__enter__()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    with pytest.raises(ValueError, match=r"other files \(no report.md\)"):
        atomic_output_dir(tmp_path / "mine", "report.md").__enter__()
    assert (tmp_path / "mine" / "notes.txt").exists()


def _unwritable(tmp_path: Path) -> Path:
    if os.geteuid() == 0:  # root writes anywhere a chmod forbids; sysfs refuses new entries to root too
        return Path("/sys/pma_gym_test_out")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    return ro / "out"


def test_unwritable_parent_gives_one_line(tmp_path):
    out = _unwritable(tmp_path)
    with pytest.raises(ValueError, match="cannot write the output folder") as err:
        atomic_output_dir(out, "report.md").__enter__()
    assert "\n" not in str(err.value) and str(out) in str(err.value)


HOLD = """
import sys, time
from pma_gym.output import atomic_output_dir
with atomic_output_dir(sys.argv[1], "report.md") as tmp:
    print("holding", flush=True)
    sys.stdin.read()
"""


def test_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path):
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert holder.stdout.readline().strip() == "holding"
        with pytest.raises(ValueError, match="being written by another process"):
            atomic_output_dir(out, "report.md").__enter__()
    finally:
        holder.communicate("")
    assert holder.returncode == 0 and out.is_dir() and _siblings(out) == []
    with atomic_output_dir(out, "report.md"):  # free again once the first is done
        pass


def _start_reproduce(out: Path) -> tuple[subprocess.Popen, str]:
    """``pma-gym reproduce --out OUT`` (all 19 runs) started; returns once its progress bar shows."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=ROOT)
    # SIGINT as a terminal sends it, also when this suite runs in the background (which ignores it)
    proc = subprocess.Popen([sys.executable, "-m", "pma_gym", "reproduce", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = b""
    while b"thesis runs" not in seen:
        chunk = os.read(proc.stderr.fileno(), 4096)
        assert chunk, f"reproduce ended before its first run: {seen.decode()}"
        seen += chunk
    return proc, seen.decode()


def test_interrupted_reproduce_keeps_the_old_folder_and_a_second_writer_is_refused(tmp_path):
    out = tmp_path / "reproduction"
    files = _old_folder(out)
    proc, seen = _start_reproduce(out)
    proc.send_signal(signal.SIGSTOP)  # held mid-run (and holding its lock), however slow the second start
    try:
        second = subprocess.run(
            [sys.executable, "-m", "pma_gym", "reproduce", "--only", "6", "--out", str(out)],
            capture_output=True, text=True, cwd=ROOT, timeout=300)
        assert second.returncode == 2 and "Traceback" not in second.stderr
        assert second.stderr.strip().count("\n") == 0
        assert second.stderr.startswith("pma-gym reproduce: error:") and "another process" in second.stderr
    finally:
        proc.send_signal(signal.SIGINT)  # delivered when it runs again
        proc.send_signal(signal.SIGCONT)
        _, err = proc.communicate(timeout=300)
    err = seen + err.decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].endswith("pma-gym reproduce: interrupted; an unfinished output "
                                                 "folder is not kept")
    assert {p.name: p.read_text() for p in out.iterdir()} == files
    assert _siblings(out) == []
