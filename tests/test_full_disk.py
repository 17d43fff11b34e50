"""Full disks and planted symbolic links in a run folder (issue 21: a full disk, the symlink cases).

A full disk is a tmpfs of 72 KiB, 400 KiB or 1.2 MiB mounted for the test (skipped where this
process may not mount one). The run: the reference scene at level 0 up to 4 s (400 windows),
figures on, a checkpoint after every window. For each size (the design's tolerance: none):
``tribosim run`` exits 1 with a one-line error naming results.h5 and "No space left on device",
no traceback; results.h5 is readable with as many rows as its ``windows`` attribute says;
summary.json says ``failed`` with that error; ``tribosim report`` gives no traceback and keeps
``failed``; after the tmpfs grows to 64 MiB, ``--resume`` finishes the run with results bit
for bit those of an uninterrupted run (:func:`tests.test_kill_injection.assert_identical`).
Measured: 72 KiB stops at 0 windows (the first window's file, 238 kB, does not fit; the file
of no window, 59 kB, and summary.json do: 64 KiB no longer held both once results.h5 had the
advected-heat series, and the error then named summary.json): there is no checkpoint, ``--resume`` says so in one line and ``--overwrite`` runs it; 400 KiB stops at
1 window, 1.2 MiB at 151, both with a checkpoint.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.test_kill_injection import READ_ALL, assert_identical
from tests.test_resume import sets

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "scenarios/reference.toml"
KEYS = ["mesh.level=0", "loading.t_end=4.0", "output.vtu=false",
        "output.checkpoint_interval_s=0"]


def tribosim(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def run(out: Path, *extra) -> subprocess.CompletedProcess:
    return tribosim("run", SCENARIO, "--out", str(out), *sets(KEYS), "--quiet", *extra)


@pytest.fixture
def disk(tmp_path):
    """A function mounting a tmpfs of the given size at tmp_path/disk (unmounted after)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    mounted = []

    def make(size: str) -> Path:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs",
                               str(mount)], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip()})")
        mounted.append(mount)
        return mount

    yield make
    for path in mounted:
        subprocess.run(["umount", str(path)], check=True)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reference") / "run"
    done = run(out)
    assert done.returncode == 0, done.stderr
    return out


@pytest.mark.parametrize("size, held", [("72k", 0), ("400k", 1), ("1200k", 151)])
def test_a_full_disk_stops_cleanly_reports_and_resumes_once_space_is_freed(disk, reference,
                                                                           size, held):
    out = disk(size) / "run"
    done = run(out)
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    error = done.stderr.strip().splitlines()
    assert len(error) == 1 and error[0].startswith(f"tribosim: error: {out / 'results.h5'}: "
                                                   "cannot write"), error
    assert "(No space left on device)" in error[0]
    assert f"results.h5 holds {held} windows" in error[0]
    read = subprocess.run([sys.executable, "-c", READ_ALL, str(out / "results.h5")],
                          capture_output=True, text=True, timeout=120)
    assert read.returncode == 0, read.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "No space left on device" in summary["error"]
    report = tribosim("report", str(out), "--quiet")
    assert "Traceback" not in report.stderr, report.stderr
    if held:  # the figures fit, or the disk is too full for them: one line, summary kept
        assert report.returncode == 0 or report.stderr.strip().splitlines() == [
            f"tribosim: error: {out}: cannot write the figures or VTU files (No space left on "
            "device); summary.json is unchanged"], report.stderr
    else:  # nothing to draw: one line
        assert report.returncode == 1 and report.stderr.strip().splitlines() == [
            f"tribosim: error: {out / 'results.h5'}: no window recorded (dataset windows/t is "
            "empty)"], report.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"
    subprocess.run(["mount", "-o", "remount,size=64m", str(out.parent)], check=True)
    resumed = run(out, "--resume")
    if held:
        assert resumed.returncode == 0, resumed.stderr
    else:  # the disk was full before the first checkpoint
        assert resumed.returncode == 2 and resumed.stderr.strip().splitlines() == [
            f"tribosim: error: {out}: no checkpoint (checkpoint.npz) to resume from"]
        resumed = run(out, "--overwrite")
        assert resumed.returncode == 0, resumed.stderr
    assert_identical(reference, out)


@pytest.mark.parametrize("name", [".tribosim.lock", "results.h5", "results.h5.tmp",
                                  "summary.json", "checkpoint.npz", "wear_profiles.png"])
def test_a_symlink_among_the_run_files_is_refused_naming_it(tmp_path, name):
    out, target = tmp_path / "run", tmp_path / "outside"
    out.mkdir()
    target.write_text("keep me\n")
    os.symlink(target if name == ".tribosim.lock" else tmp_path / "dangling", out / name)
    done = run(out, "--set", "loading.t_end=1.6")
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().splitlines() == [
        f"tribosim: error: {out / name}: a symbolic link (to "
        f"{target if name == '.tribosim.lock' else tmp_path / 'dangling'}); a run writes only "
        "regular files into its folder: remove the link or choose another --out"]
    assert target.read_text() == "keep me\n" and not (tmp_path / "dangling").exists()
    assert sorted(p.name for p in out.iterdir()) == [name]
