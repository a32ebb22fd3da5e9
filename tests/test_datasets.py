"""Fetching a dataset into the cache: pinned sha256, atomic, idempotent, hostile archives refused.

Every test builds its own small archive in the layout of the real one (``vamp_planner-0.6.4/
resources/<robot>/...`` with a nested ``problems.tar.bz2``) and pins its sha256 in place of the
real one; nothing here uses the network.
"""

import hashlib
import io
import os
import re
import subprocess
import sys
import tarfile
from dataclasses import replace
from pathlib import Path

import pytest

from toolbox.datasets import DatasetError, DatasetNotFound, cache_root, dataset_path
from toolbox.datasets import fetch as fetching
from toolbox.datasets.__main__ import main
from toolbox.datasets.cache import MANIFEST, verify
from toolbox.datasets.catalog import DATASETS, MOTIONBENCHMAKER

ROOT = Path(__file__).resolve().parents[1]
TOP = MOTIONBENCHMAKER.archive_root
SCENE = "world:\n  collision_objects: []\n"


def _tar(members: dict, mode: str = "w:gz") -> bytes:
    """An archive of ``members``: name -> bytes, or a TarInfo for links and other kinds."""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode=mode) as archive:
        for name, content in members.items():
            if isinstance(content, tarfile.TarInfo):
                archive.addfile(content)
                continue
            info = tarfile.TarInfo(name)
            info.size = len(content)
            archive.addfile(info, io.BytesIO(content))
    return buffer.getvalue()


def _problems(robot: str, extra: dict | None = None) -> bytes:
    return _tar({f"problems/box_{robot}/scene0001.yaml": SCENE.encode(),
                 f"problems/box_{robot}/request0001.yaml": b"group_name: arm\n", **(extra or {})}, "w:bz2")


def _sdist(extra: dict | None = None, problems: bytes | None = None) -> dict:
    members = {f"{TOP}/LICENSE.txt": b"Apache License 2.0\n", f"{TOP}/resources/capt_demo.gif": b"GIF89a",
               f"{TOP}/resources/fetch/fetch.urdf": b"<robot/>"}
    for robot in ("panda", "ur5"):
        members[f"{TOP}/resources/{robot}/{robot}.urdf"] = f"<robot name='{robot}'/>".encode()
        members[f"{TOP}/resources/{robot}/meshes/collision/link0.obj"] = b"v 0 0 0\n"
        members[f"{TOP}/resources/{robot}/problems.tar.bz2"] = problems or _problems(robot)
    return {**members, **(extra or {})}


def _link(name: str, target: str, kind=tarfile.SYMTYPE) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.type, info.linkname = kind, target
    return info


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TOOLBOX_DATA", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def pin(tmp_path, monkeypatch):
    """Write an archive to a file and pin its sha256 as motionbenchmaker's; its path."""
    def pinned(data: bytes) -> Path:
        path = tmp_path / MOTIONBENCHMAKER.filename
        path.write_bytes(data)
        entry = replace(MOTIONBENCHMAKER, sha256=hashlib.sha256(data).hexdigest(), size_bytes=len(data))
        monkeypatch.setitem(DATASETS, entry.name, entry)
        return path
    return pinned


def _no_network(*args, **kwargs):
    raise AssertionError("the network was used")


def test_fetch_keeps_only_the_robots_with_problems_unpacked_per_family(cache, pin, capsys):
    archive = pin(_tar(_sdist()))
    assert main(["fetch", "motionbenchmaker", "--archive", str(archive)]) == 0
    folder = cache / "motionbenchmaker"
    assert dataset_path("motionbenchmaker") == folder
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    assert files == sorted(["LICENSE.txt", MANIFEST] + [
        f"{robot}/{rel}" for robot in ("panda", "ur5") for rel in (
            "meshes/collision/link0.obj", "meshes/package.xml", "problems/box/request0001.yaml",
            "problems/box/scene0001.yaml", f"{robot}.urdf")])
    assert "<name>meshes</name>" in (folder / "panda/meshes/package.xml").read_text()
    assert (folder / "panda/problems/box/scene0001.yaml").read_text() == SCENE
    assert os.listdir(cache) == ["motionbenchmaker"]  # no staging folder left behind
    assert verify(folder, DATASETS["motionbenchmaker"].sha256) == (len(files) - 1, [])
    out, err = capsys.readouterr()
    assert out.strip() == str(folder)
    assert re.fullmatch(r"motionbenchmaker: sha256 [0-9a-f]{64} verified; 11 files in .*\n", err)


def test_second_fetch_verifies_and_downloads_nothing(cache, pin, capsys, monkeypatch):
    archive = pin(_tar(_sdist()))
    assert main(["fetch", "motionbenchmaker", "--archive", str(archive)]) == 0
    monkeypatch.setattr(fetching.urllib.request, "urlopen", _no_network)
    capsys.readouterr()
    assert main(["fetch", "motionbenchmaker"]) == 0
    assert capsys.readouterr().err == (f"motionbenchmaker is already in {cache / 'motionbenchmaker'} "
                                       "(11 files verified)\n")


def test_a_changed_file_is_noticed_and_fetched_again(cache, pin, capsys):
    archive = pin(_tar(_sdist()))
    main(["fetch", "motionbenchmaker", "--archive", str(archive)])
    urdf = cache / "motionbenchmaker/panda/panda.urdf"
    urdf.write_text("edited")
    assert main(["fetch", "motionbenchmaker", "--archive", str(archive)]) == 0
    assert "panda/panda.urdf: changed" in capsys.readouterr().err
    assert urdf.read_text() == "<robot name='panda'/>"
    assert os.listdir(cache) == ["motionbenchmaker"]


def test_download_shows_progress_and_checks_the_sha256(cache, pin, capsys, monkeypatch):
    data = _tar(_sdist())
    pin(data)
    seen = []

    def urlopen(request, timeout):
        seen.append(request.full_url)
        return io.BytesIO(data)

    monkeypatch.setattr(fetching.urllib.request, "urlopen", urlopen)
    assert main(["fetch", "motionbenchmaker"]) == 0
    assert seen == [MOTIONBENCHMAKER.url]
    assert re.search(rf"downloading {MOTIONBENCHMAKER.filename}: 0\.0/0\.0 MB \(100%\)\n",
                     capsys.readouterr().err)


def test_a_sha256_mismatch_is_refused_in_one_line_and_installs_nothing(cache, pin, tmp_path, capsys):
    pin(_tar(_sdist()))
    other = tmp_path / "other.tar.gz"
    other.write_bytes(_tar(_sdist({f"{TOP}/resources/panda/extra.txt": b"x"})))
    assert main(["fetch", "motionbenchmaker", "--archive", str(other)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "sha256 mismatch: expected " in err and "nothing was installed" in err
    with pytest.raises(DatasetNotFound):
        dataset_path("motionbenchmaker")
    assert not cache.exists() or os.listdir(cache) == []


def test_a_failed_download_is_one_line(cache, capsys, monkeypatch):
    def offline(request, timeout):
        raise OSError("Network is unreachable")

    monkeypatch.setattr(fetching.urllib.request, "urlopen", offline)
    assert main(["fetch", "motionbenchmaker"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "download failed (Network is unreachable)" in err and "--archive" in err


HOSTILE = {
    "parent": {f"{TOP}/resources/panda/../../evil.txt": b"x"},
    "absolute": {"/tmp/evil.txt": b"x"},
    "symlink_out": {f"{TOP}/resources/panda/meshes/evil": _link(f"{TOP}/resources/panda/meshes/evil", "/etc/passwd")},
    "symlink_in": {f"{TOP}/resources/panda/alias.urdf": _link(f"{TOP}/resources/panda/alias.urdf", "panda.urdf")},
    "hardlink": {f"{TOP}/resources/panda/hard": _link(f"{TOP}/resources/panda/hard", "/etc/passwd", tarfile.LNKTYPE)},
    "device": {f"{TOP}/resources/panda/dev": _link(f"{TOP}/resources/panda/dev", "", tarfile.CHRTYPE)},
}


@pytest.mark.parametrize("filtered", [True, False], ids=["data_filter", "own_checks"])
@pytest.mark.parametrize("extra", HOSTILE.values(), ids=HOSTILE.keys())
def test_hostile_archives_are_refused(cache, pin, tmp_path, monkeypatch, extra, filtered):
    if not filtered:  # a Python without tarfile.data_filter (before 3.11.4)
        monkeypatch.delattr(tarfile, "data_filter", raising=False)
    archive = pin(_tar(_sdist(extra)))
    with pytest.raises(DatasetError, match="refusing"):
        fetching.fetch("motionbenchmaker", archive=archive, out=io.StringIO())
    assert not (tmp_path / "evil.txt").exists() and not Path("/tmp/evil.txt").exists()
    assert os.listdir(cache) == []  # the staging folder is removed too


HOSTILE_PROBLEMS = {
    "parent": ({"problems/../../evil.yaml": b"x"}, "refusing"),
    "symlink": ({"problems/box_panda/s.yaml": _link("problems/box_panda/s.yaml", "/etc/passwd")}, "refusing"),
    "elsewhere": ({"problems/box_panda/deeper/scene.yaml": b"x"}, "unexpected member"),
}


@pytest.mark.parametrize("extra, message", HOSTILE_PROBLEMS.values(), ids=HOSTILE_PROBLEMS.keys())
def test_hostile_problem_archives_are_refused(cache, pin, extra, message):
    archive = pin(_tar(_sdist(problems=_problems("panda", extra))))
    with pytest.raises(DatasetError, match=message):
        fetching.fetch("motionbenchmaker", archive=archive, out=io.StringIO())
    assert os.listdir(cache) == []


@pytest.mark.parametrize("payload, message", [
    (b"BZh91AY&SY not really bzip2", "corrupt problem archive"),
    (_problems("panda")[:60], "corrupt problem archive"),
], ids=["garbage", "truncated"])
def test_a_corrupt_problem_archive_is_one_clear_error(cache, pin, payload, message):
    archive = pin(_tar(_sdist(problems=payload)))
    with pytest.raises(DatasetError, match=re.escape(f"{TOP}/resources/panda/problems.tar.bz2: {message}")):
        fetching.fetch("motionbenchmaker", archive=archive, out=io.StringIO())


def test_a_corrupt_archive_is_one_clear_error(cache, pin):
    archive = pin(_tar(_sdist())[:200])
    with pytest.raises(DatasetError, match="corrupt archive"):
        fetching.fetch("motionbenchmaker", archive=archive, out=io.StringIO())


def test_dataset_path_names_the_command_when_missing(cache, capsys):
    with pytest.raises(DatasetNotFound, match=re.escape("run `python -m toolbox.datasets fetch motionbenchmaker`")):
        dataset_path("motionbenchmaker")
    assert main(["path", "motionbenchmaker"]) == 1
    assert "not found" in capsys.readouterr().err


def test_an_unknown_dataset_suggests_the_close_one(cache, capsys):
    with pytest.raises(ValueError, match=r"unknown dataset 'motionbenchmakr' \(did you mean 'motionbenchmaker'\?\)"):
        dataset_path("motionbenchmakr")
    assert main(["fetch", "motionbenchmakr"]) == 2
    assert capsys.readouterr().err.startswith("error: unknown dataset 'motionbenchmakr'")


def test_cache_root_order(monkeypatch, tmp_path):
    monkeypatch.setenv("TOOLBOX_DATA", str(tmp_path / "a"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "b"))
    assert cache_root() == tmp_path / "a"
    monkeypatch.delenv("TOOLBOX_DATA")
    assert cache_root() == tmp_path / "b" / "toolbox"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative")  # ignored, as the XDG spec says
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_root() == tmp_path / "home" / ".cache" / "toolbox"


def test_the_command_lists_the_datasets(cache):
    result = subprocess.run([sys.executable, "-m", "toolbox.datasets", "list"], capture_output=True,
                            text=True, cwd=ROOT, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[0] == f"cache: {cache}  (set TOOLBOX_DATA to move it)"
    assert result.stdout.splitlines()[1].startswith("motionbenchmaker: ") and "not fetched" in result.stdout


def test_an_unwritable_cache_is_one_line(tmp_path, pin, monkeypatch, capsys):
    archive = pin(_tar(_sdist()))
    (tmp_path / "file").write_text("not a folder")
    monkeypatch.setenv("TOOLBOX_DATA", str(tmp_path / "file" / "cache"))
    assert main(["fetch", "motionbenchmaker", "--archive", str(archive)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
