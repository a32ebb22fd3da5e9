"""Files named by a scenario, an archive or --out: refused in one line when they are not regular
files or folders of bounded size, before anything reads them whole.

Every hostile file is built here in tmp_path: sparse files (``os.truncate`` to 20 GB costs no
disk), FIFOs, ``/dev/zero``, symlinks, deeply nested JSON, and tar archives of many large
members, highly compressible and written as a stream, so that the disk holds a few MB. Each
case asserts one line, exit status 2 for a command, nothing written, and (where Python code
does the reading) a bounded tracemalloc peak.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import subprocess
import sys
import tarfile
import threading
import tracemalloc
from dataclasses import replace
from pathlib import Path

import pytest

from toolbox import run as run_command
from toolbox import safe_files
from toolbox.datasets import DatasetError
from toolbox.datasets import fetch as fetching
from toolbox.datasets.__main__ import main as datasets_main
from toolbox.datasets.cache import verify
from toolbox.datasets.catalog import DATASETS, MOTIONBENCHMAKER
from toolbox.domain import ConfigError
from toolbox.safe_files import FileProblem
from toolbox.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]
BIG = 20 << 30  # 20 GB, sparse
TOP = MOTIONBENCHMAKER.archive_root


def _sparse(path: Path, size: int = BIG) -> Path:
    path.touch()
    os.truncate(path, size)
    return path


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def _finishes(call, *args, **kwargs):
    """``call(*args, **kwargs)`` in a thread with a generous join as a hang guard: its result or
    its exception (never a wall-clock bound on how fast it is)."""
    outcome = {}

    def target():
        try:
            outcome["value"] = call(*args, **kwargs)
        except BaseException as error:  # noqa: BLE001 - handed to the test
            outcome["error"] = error

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(120)
    assert not thread.is_alive(), f"{call.__name__} blocked"
    if "error" in outcome:
        raise outcome["error"]
    return outcome.get("value")


def _peak(call, *args, **kwargs) -> tuple[BaseException, int]:
    """The exception ``call`` raises and the tracemalloc peak (bytes) while it ran."""
    tracemalloc.start()
    try:
        _finishes(call, *args, **kwargs)
    except BaseException as error:  # noqa: BLE001
        return error, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    raise AssertionError(f"{call.__name__} accepted the file")


# --- the readers ----------------------------------------------------------------------------
def test_a_sparse_20_gb_file_is_refused_by_its_size_in_bounded_memory(tmp_path):
    path = _sparse(tmp_path / "big.bin")
    error, peak = _peak(safe_files.read_bytes, path, 1 << 20, "data file")
    assert str(error) == f"{path}: data file is larger than 1048576 bytes (1 MiB)"
    assert peak < 1 << 20


@pytest.mark.parametrize("make, kind", [
    (lambda t: _fifo(t / "fifo"), "a FIFO"),
    (lambda t: Path("/dev/zero"), "a character device"),
    (lambda t: t, "a directory"),
    (lambda t: _symlinked(t, Path("/dev/zero")), "a character device"),
], ids=["fifo", "dev-zero", "directory", "symlink-to-dev-zero"])
def test_special_files_are_refused_without_opening_them(tmp_path, make, kind):
    path = make(tmp_path)
    with pytest.raises(FileProblem, match=re.escape(f"{path}: cannot read mesh file: it is {kind}, "
                                                    "not a regular file")):
        _finishes(safe_files.read_bytes, path, 1 << 20, "mesh file")


def _symlinked(folder: Path, target: Path) -> Path:
    link = folder / "link"
    link.symlink_to(target)
    return link


def test_copy_at_most_stops_one_byte_past_its_limit():
    with open("/dev/zero", "rb") as zeros:
        assert safe_files.copy_at_most(zeros, io.BytesIO(), 3 << 20) == (3 << 20) + 1


def test_folders_are_folders_of_bounded_entries(tmp_path):
    for name in "abcdef":
        (tmp_path / name).touch()
    assert safe_files.list_folder(tmp_path, "problem folder", max_entries=6) == list("abcdef")
    with pytest.raises(FileProblem, match=re.escape(f"{tmp_path}: problem folder holds more than 5 entries")):
        safe_files.list_folder(tmp_path, "problem folder", max_entries=5)
    with pytest.raises(FileProblem, match=re.escape("/dev/zero: problem folder is a character device, not a folder")):
        safe_files.check_folder("/dev/zero", "problem folder")
    fifo = _fifo(tmp_path / "fifo")
    with pytest.raises(FileProblem, match=re.escape(f"{fifo}: folder is a FIFO, not a folder")):
        _finishes(safe_files.list_folder, fifo)


def test_json_nested_past_the_cap_is_one_line_not_a_recursion_error(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 200_000 + "]" * 200_000)
    error, peak = _peak(safe_files.read_json, path, 1 << 20, "seed library file")
    assert isinstance(error, FileProblem)
    assert str(error) == f"{path}: seed library file is nested 200000 levels deep (at most 64)"
    assert peak < 8 << 20


def test_json_depth_counts_no_bracket_inside_a_string():
    doc = {"a": ["[[[[", {"b": "\\\"]]]{{"}], "c": [[1, 2], [3]]}
    data = json.dumps(doc).encode()
    assert safe_files.json_depth(data) == 3
    assert safe_files.parse_json(data, "x.json") == doc
    with pytest.raises(FileProblem, match=re.escape("x.json: JSON file is not JSON: Expecting value "
                                                    "(line 2, column 1)")):
        safe_files.parse_json(b'{"a":\n', "x.json")


# --- files a scenario names -----------------------------------------------------------------
SCENARIO = """\
name: files
random_seed: 1
train: 2
test: 2
slots: 1
domain:
  kind: manipulation
{section}methods:
  - {{kind: static_greedy}}
"""


def _scenario(tmp_path: Path, section: str) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(SCENARIO.format(section=section))
    return path


def _urdf(folder: Path, mesh: str, name: str = "arm.urdf") -> Path:
    path = folder / name
    path.write_text(f'<robot name="arm"><link name="base"><collision><geometry>'
                    f'<mesh filename="{mesh}"/></geometry></collision></link></robot>\n')
    return path


def _load_problem(path: Path) -> str:
    """The one line load_scenario refuses ``path`` with (its memory bounded)."""
    error, peak = _peak(load_scenario, path)
    assert isinstance(error, ScenarioError), error
    assert len(str(error).splitlines()) == 1 and peak < 32 << 20
    return str(error)


def _mesh_sparse(t: Path) -> str:
    _sparse(t / "big.obj")
    return "big.obj"


def _mesh_linked_to_zero(t: Path) -> str:
    (t / "meshes").mkdir()
    (t / "meshes" / "link.obj").symlink_to("/dev/zero")
    return "package://arm_meshes/link.obj"


ROBOT_CASES = {
    "packages-dev-zero": (lambda t: "  robot: {packages: {x: /dev/zero}}\n",
                          "8:25: domain.robot.packages.x: not a folder: /dev/zero (it is a character device)"),
    "packages-fifo": (lambda t: f"  robot: {{packages: {{x: {_fifo(t / 'fifo')}}}}}\n",
                      "8:25: domain.robot.packages.x: not a folder: {t}/fifo (it is a FIFO)"),
    "model-sparse-20GB": (lambda t: f"  robot: {{model: {_sparse(t / 'big.urdf').name}}}\n",
                          "8:18: domain.robot.model: {t}/big.urdf: file is larger than 268435456 bytes (256 MiB)"),
    "model-sparse-17MiB": (lambda t: f"  robot: {{model: {_sparse(t / 'm.urdf', 17 << 20).name}}}\n",
                           "8:18: domain.robot.model: {t}/m.urdf: robot model file is larger than "
                           "16777216 bytes (16 MiB)"),
    "model-fifo": (lambda t: f"  robot: {{model: {_fifo(t / 'arm.urdf').name}}}\n",
                   "8:18: domain.robot.model: not a regular file: {t}/arm.urdf (it is a FIFO)"),
    "mesh-sparse-20GB": (lambda t: f"  robot: {{model: {_urdf(t, _mesh_sparse(t)).name}}}\n",
                         "8:18: domain.robot.model: {t}/big.obj: mesh file is larger than 67108864 bytes "
                         "(64 MiB) (named in {t}/arm.urdf)"),
    "mesh-dev-zero-as-entities": (lambda t: f"  robot: {{model: {_urdf(t, '&#47;dev&#47;zero').name}}}\n",
                                  "8:18: domain.robot.model: /dev/zero: cannot read mesh file: it is a character "
                                  "device, not a regular file"),
    "mesh-symlink-to-dev-zero": (lambda t: f"  robot: {{model: {_urdf(t, _mesh_linked_to_zero(t)).name}, "
                                           "packages: {arm_meshes: meshes}}\n",
                                 "8:18: domain.robot.model: {t}/meshes/link.obj: cannot read mesh file: "
                                 "it is a character device, not a regular file"),
    "srdf-dev-zero": (lambda t: "  robot: {srdf: /dev/zero}\n",
                      "8:17: domain.robot.srdf: not a regular file: /dev/zero (it is a character device)"),
    "srdf-sparse": (lambda t: f"  robot: {{srdf: {_sparse(t / 'arm.srdf', 5 << 20).name}}}\n",
                    "8:17: domain.robot.srdf: {t}/arm.srdf: SRDF file is larger than 4194304 bytes (4 MiB)"),
    "library-nested-json": (lambda t: _deep_library(t),
                            "8:25: domain.seeds.library_file: {t}/deep.json: seed library file is nested "
                            "100000 levels deep (at most 64)"),
    "library-not-a-mapping": (lambda t: _library(t, "[]"),
                              "8:25: domain.seeds.library_file: {t}/lib.json: not a 'toolbox seed library' "
                              "file of version 1"),
    "problems-dev-zero": (lambda t: "  scenes: {kind: moveit_problems, problems: /dev/zero}\n",
                          "8:45: domain.scenes.problems: not a folder: /dev/zero (it is a character device)"),
    "problems-a-package-xml": (lambda t: _problems_file(t),
                               "8:45: domain.scenes.problems: not a folder: {t}/package.xml (it is a regular file)"),
    "scene-file-mesh-fifo": (lambda t: _scene_with_mesh(t),
                             "domain.scenes.train.0.file: {t}/parts/m.obj: cannot read mesh file: it is "
                             "a FIFO, not a regular file (named in {t}/scene.sdf)"),
}


def _deep_library(t: Path) -> str:
    (t / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    return "  seeds: {library_file: deep.json}\n"


def _library(t: Path, text: str) -> str:
    (t / "lib.json").write_text(text)
    return "  seeds: {library_file: lib.json}\n"


def _problems_file(t: Path) -> str:
    (t / "package.xml").write_text("<package/>")
    return "  scenes: {kind: moveit_problems, problems: package.xml}\n"


def _scene_with_mesh(t: Path) -> str:
    (t / "parts").mkdir()
    _fifo(t / "parts" / "m.obj")
    (t / "scene.sdf").write_text('<sdf version="1.9"><model name="m"><link name="l"><collision name="c">'
                                 '<geometry><mesh><uri>package://parts/m.obj</uri></mesh></geometry>'
                                 '</collision></link></model></sdf>\n')
    return ("  scenes:\n    kind: scene_files\n    packages: {parts: parts}\n    start_rad: [0, 0, 0, 0, 0, 0, 0]\n"
            "    goal_rad: [0, 0, 0, 0, 0, 0, 0]\n    train: [scene.sdf]\n    test: [scene.sdf]\n")


@pytest.mark.parametrize("section, message", ROBOT_CASES.values(), ids=ROBOT_CASES.keys())
def test_a_scenario_naming_a_hostile_file_is_one_located_line(tmp_path, section, message):
    path = _scenario(tmp_path, section(tmp_path))
    problem = _load_problem(path)
    assert problem.startswith(f"{path}:") and message.format(t=tmp_path) in problem, problem


@pytest.mark.parametrize("case", ["packages-dev-zero", "model-sparse-20GB", "library-nested-json",
                                  "problems-dev-zero"])
def test_the_run_refuses_it_with_exit_2_and_writes_nothing(tmp_path, case):
    section, message = ROBOT_CASES[case]
    path = _scenario(tmp_path, section(tmp_path))
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "toolbox.run", str(path), "--out", str(out)],
                            capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert message.format(t=tmp_path) in result.stderr, result.stderr
    assert not out.exists()


# --- when the domain is built (models made in code skip the scenario's checks) ---------------
def _robot(**fields):
    from toolbox.manipulation.robot.config import RobotConfig

    return RobotConfig.model_construct(**{**RobotConfig().model_dump(), **fields})


@pytest.mark.parametrize("fields, loc, message", [
    (lambda t: {"packages": {"x": "/dev/zero"}}, ("robot", "packages", "x"),
     "/dev/zero: package folder is a character device, not a folder"),
    (lambda t: {"packages": {"x": str(_fifo(t / "fifo"))}}, ("robot", "packages", "x"),
     "package folder is a FIFO, not a folder"),
    (lambda t: {"model": str(_sparse(t / "arm.urdf"))}, ("robot", "model"),
     "arm.urdf: robot model file is larger than 16777216 bytes (16 MiB)"),
    (lambda t: {"model": str(_urdf(t, "/dev/zero"))}, ("robot", "model"),
     "/dev/zero: cannot read mesh file: it is a character device, not a regular file"),
    (lambda t: {"collision_spheres": str(_urdf(t, _mesh_sparse(t)))}, ("robot", "collision_spheres"),
     "big.obj: mesh file is larger than 67108864 bytes (64 MiB)"),
], ids=["packages-dev-zero", "packages-fifo", "model-sparse", "mesh-dev-zero", "spheres-mesh-sparse"])
def test_building_the_robot_checks_its_files_before_drake_reads_them(tmp_path, fields, loc, message):
    from toolbox.manipulation.robot.chain import read_kinematics

    with pytest.raises(ConfigError, match=re.escape(message)) as error:
        _finishes(read_kinematics, _robot(**fields(tmp_path)))
    assert error.value.loc == loc and len(str(error.value).splitlines()) == 1


@pytest.mark.parametrize("fields, loc, drake", [
    (lambda t: {"model": str(_text(t / "arm.urdf", '<robot name="arm"><link name="a">'))}, ("robot", "model"),
     "arm.urdf: "),
    (lambda t: {"packages": {"x": str(_text(t / "package.xml", "<package><name>x"))}}, ("robot", "packages", "x"),
     "package.xml: PackageMap"),
], ids=["urdf-not-xml", "package-xml-not-xml"])
def test_drake_errors_become_one_line_at_their_key(tmp_path, fields, loc, drake):
    from toolbox.manipulation.robot.plant import build_robot_diagram

    with pytest.raises(ConfigError, match=re.escape(drake)) as error:
        build_robot_diagram(None, _robot(**fields(tmp_path)))
    assert error.value.loc == loc and len(str(error.value).splitlines()) == 1


def _text(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_a_problem_folder_that_is_a_device_is_one_line_when_the_scenes_are_split():
    from toolbox.manipulation.scene.moveit import split_problems
    from toolbox.manipulation.scene.config import MoveItProblems

    with pytest.raises(ConfigError, match=re.escape("/dev/zero: problem folder is a character device, "
                                                    "not a folder")) as error:
        split_problems(MoveItProblems.model_construct(**{**MoveItProblems().model_dump(), "problems": "/dev/zero"}))
    assert error.value.loc == ("scenes", "problems")


# --- --out ----------------------------------------------------------------------------------
SYNTHETIC = ROOT / "scenarios" / "quickstart_synthetic.yaml"


def _run_file(out: Path, name: str, make) -> Path:
    out.mkdir()
    make(out / name)
    return out


@pytest.mark.parametrize("out, message", [
    (lambda t: Path("/proc/toolbox-out"), "--out /proc/toolbox-out: "),  # cannot create a folder in
    (lambda t: Path("/sys/toolbox-out"), "--out /sys/toolbox-out: "),    # it, or it is not writable
    (lambda t: _text(t / "file", "x"), "is a regular file, not a folder"),
    (lambda t: _text(t / "file", "x") / "below", "file is a regular file, not a folder"),
    (lambda t: Path("/dev/zero"), "--out /dev/zero: /dev/zero is a character device, not a folder"),
    (lambda t: _run_file(t / "out", "run.log", _fifo), "run.log is a FIFO, not a regular file"),
    (lambda t: _run_file(t / "out", "store.sqlite.lock", Path.mkdir), "store.sqlite.lock is a directory, not a regular file"),
    (lambda t: _run_file(t / "out", "store.sqlite", lambda p: p.write_text("not sqlite")),
     "store.sqlite is not an evaluation store (not an SQLite database)"),
], ids=["proc", "sys", "a-file", "below-a-file", "dev-zero", "fifo-log", "lock-folder", "garbage-store"])
def test_an_unusable_out_folder_is_one_line_and_exit_2(tmp_path, capsys, out, message):
    folder = out(tmp_path)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert _finishes(run_command.main, [str(SYNTHETIC), "--out", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing written


def test_a_lock_file_linked_elsewhere_is_refused_and_left_alone(tmp_path, capsys):
    target = _text(tmp_path / "precious.txt", "keep me\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "store.sqlite.lock").symlink_to(target)
    assert run_command.main([str(SYNTHETIC), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the lock file is a symbolic link" in err, err
    assert target.read_text() == "keep me\n" and os.listdir(out) == ["store.sqlite.lock"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_an_unwritable_out_folder_is_one_line(tmp_path, capsys):
    tmp_path.chmod(0o555)
    try:
        assert run_command.main([str(SYNTHETIC), "--out", str(tmp_path / "out")]) == 2
    finally:
        tmp_path.chmod(0o755)
    assert capsys.readouterr().err == f"--out {tmp_path / 'out'}: {tmp_path} is not writable\n"


# --- dataset archives -----------------------------------------------------------------------
@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TOOLBOX_DATA", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.mark.parametrize("archive, message", [
    (lambda t: Path("/dev/zero"), "/dev/zero: cannot read archive: it is a character device, not a regular file"),
    (lambda t: Path("/dev/urandom"), "/dev/urandom: cannot read archive: it is a character device"),
    (lambda t: _fifo(t / "a.tar.gz"), "a.tar.gz: cannot read archive: it is a FIFO, not a regular file"),
    (lambda t: _sparse(t / "a.tar.gz"), "a.tar.gz: archive is larger than 268435456 bytes (256 MiB)"),
], ids=["dev-zero", "dev-urandom", "fifo", "sparse-20GB"])
def test_a_hostile_archive_file_is_refused_before_it_is_read(cache, tmp_path, capsys, archive, message):
    path = archive(tmp_path)
    tracemalloc.start()
    try:
        status = _finishes(datasets_main, ["fetch", "motionbenchmaker", "--archive", str(path)])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and message in err and "nothing was installed" in err, err
    assert peak < 4 << 20 and os.listdir(cache) == []


def test_the_command_refuses_a_fifo_archive_with_exit_2(cache, tmp_path):
    fifo = _fifo(tmp_path / "a.tar.gz")
    result = subprocess.run([sys.executable, "-m", "toolbox.datasets", "fetch", "motionbenchmaker",
                             "--archive", str(fifo)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "it is a FIFO" in result.stderr


class _Zeros(io.RawIOBase):
    """``size`` zero bytes, made as they are read (no big buffer)."""

    def __init__(self, size: int) -> None:
        self.left = size

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        n = min(len(buffer), self.left)
        buffer[:n] = bytes(n)
        self.left -= n
        return n


def _archive(path: Path, members: list, mode: str = "w:gz", **options) -> Path:
    """A tar archive written as a stream: ``(name, size)`` members of zeros, or TarInfos."""
    with tarfile.open(path, mode, **options) as archive:
        for member in members:
            if isinstance(member, tarfile.TarInfo):
                archive.addfile(member)
                continue
            info = tarfile.TarInfo(member[0])
            info.size = member[1]
            archive.addfile(info, _Zeros(member[1]))
    return path


def _problems_archive(members: list) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:bz2", compresslevel=1) as archive:
        for name, size in members:
            info = tarfile.TarInfo(name)
            info.size = size
            archive.addfile(info, _Zeros(size))
    return buffer.getvalue()


def _pinned(monkeypatch, path: Path) -> Path:
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    monkeypatch.setitem(DATASETS, "motionbenchmaker", replace(MOTIONBENCHMAKER, sha256=digest))
    return path


def _refused(cache: Path, archive: Path, message: str) -> None:
    tracemalloc.start()
    try:
        with pytest.raises(DatasetError, match=re.escape(message)) as error:
            fetching.fetch("motionbenchmaker", archive=archive, out=io.StringIO())
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(str(error.value).splitlines()) == 1
    assert peak < 16 << 20  # streamed: a few 1 MiB chunks, whatever the members hold
    assert os.listdir(cache) == []  # no staging folder, no copy of the archive left


def test_many_60_mb_members_stop_at_the_total_cap_and_nothing_remains(cache, tmp_path, monkeypatch):
    members = [(f"{TOP}/resources/fetch/part{i}.bin", 60 << 20) for i in range(9)]  # 540 MiB
    archive = _pinned(monkeypatch, _archive(tmp_path / "bomb.tar.gz", members, compresslevel=1))
    assert archive.stat().st_size < 4 << 20
    _refused(cache, archive, f"refusing archive member '{TOP}/resources/fetch/part8.bin': the members "
                             "hold more than 536870912 bytes (512 MiB) in all")


def test_kept_members_count_towards_the_total_before_they_are_written(cache, tmp_path, monkeypatch):
    monkeypatch.setattr(fetching, "MAX_UNPACKED_BYTES", 10 << 20)
    members = [(f"{TOP}/resources/panda/meshes/m{i}.obj", 4 << 20) for i in range(3)]
    archive = _pinned(monkeypatch, _archive(tmp_path / "a.tar.gz", members))
    _refused(cache, archive, f"refusing archive member '{TOP}/resources/panda/meshes/m2.obj': the "
                             "members hold more than 10485760 bytes (10 MiB) in all")


def test_a_member_over_the_per_file_cap_is_refused(cache, tmp_path, monkeypatch):
    members = [(f"{TOP}/resources/panda/meshes/huge.obj", (64 << 20) + 1)]
    archive = _pinned(monkeypatch, _archive(tmp_path / "a.tar.gz", members, compresslevel=1))
    _refused(cache, archive, f"refusing archive member '{TOP}/resources/panda/meshes/huge.obj': "
                             "67108865 bytes (more than 67108864)")


def _with_problems(path: Path, problems: bytes) -> Path:
    with tarfile.open(path, "w:gz") as archive:
        info = tarfile.TarInfo(f"{TOP}/resources/panda/problems.tar.bz2")
        info.size = len(problems)
        archive.addfile(info, io.BytesIO(problems))
    return path


def test_a_problem_archive_bomb_stops_at_the_same_total(cache, tmp_path, monkeypatch):
    monkeypatch.setattr(fetching, "MAX_UNPACKED_BYTES", 5 << 19)  # the outer member counts too
    problems = _problems_archive([(f"problems/box_panda/scene000{i}.yaml", 1 << 20) for i in range(3)])
    _refused(cache, _pinned(monkeypatch, _with_problems(tmp_path / "a.tar.gz", problems)),
             "refusing archive member 'problems/box_panda/scene0002.yaml': the members hold more than "
             "2621440 bytes (2560 KiB) in all")


def test_a_problem_file_over_its_readers_limit_is_refused_before_it_is_written(cache, tmp_path, monkeypatch):
    problems = _problems_archive([("problems/box_panda/scene0001.yaml", 60 << 20)])
    _refused(cache, _pinned(monkeypatch, _with_problems(tmp_path / "a.tar.gz", problems)),
             "refusing archive member 'problems/box_panda/scene0001.yaml': 62914560 bytes (more than "
             "1048576, a problem file's limit)")


def test_the_member_count_is_capped(cache, tmp_path, monkeypatch):
    monkeypatch.setattr(fetching, "MAX_MEMBERS", 50)
    members = [(f"{TOP}/resources/fetch/{i}", 0) for i in range(51)]
    archive = _pinned(monkeypatch, _archive(tmp_path / "a.tar.gz", members))
    _refused(cache, archive, "more than 50 archive members; refusing the archive")


def _gnu_long_name() -> tarfile.TarInfo:
    return tarfile.TarInfo(f"{TOP}/resources/fetch/" + "n" * (2 << 20))


def _pax_comment() -> tarfile.TarInfo:
    info = tarfile.TarInfo(f"{TOP}/resources/fetch/x")
    info.pax_headers = {"comment": "c" * (2 << 20)}
    return info


def _sparse_member() -> tarfile.TarInfo:
    info = tarfile.TarInfo(f"{TOP}/resources/panda/meshes/s.obj")
    info.type = tarfile.GNUTYPE_SPARSE
    return info


@pytest.mark.parametrize("member, tar_format, message", [
    (_gnu_long_name, tarfile.GNU_FORMAT, "bytes (more than 1048576 bytes (1 MiB))"),
    (_pax_comment, tarfile.PAX_FORMAT, "refusing an archive header block of"),
    (_sparse_member, tarfile.GNU_FORMAT, f"refusing archive member '{TOP}/resources/panda/meshes/s.obj': a sparse file"),
], ids=["gnu-long-name", "pax-header", "sparse-member"])
def test_headers_tarfile_would_read_whole_are_refused_first(cache, tmp_path, monkeypatch, member, tar_format, message):
    archive = _pinned(monkeypatch, _archive(tmp_path / "a.tar.gz", [member()], format=tar_format))
    _refused(cache, archive, message)


def test_a_link_out_of_the_folder_and_a_member_through_it_are_refused(cache, tmp_path, monkeypatch):
    link = tarfile.TarInfo(f"{TOP}/resources/panda/meshes")
    link.type, link.linkname = tarfile.SYMTYPE, str(tmp_path / "outside")
    archive = _pinned(monkeypatch, _archive(tmp_path / "a.tar.gz", [
        link, (f"{TOP}/resources/panda/meshes/evil.obj", 10)]))
    _refused(cache, archive, f"refusing archive member '{TOP}/resources/panda/meshes'")
    assert not (tmp_path / "outside").exists()


def test_a_copy_stops_at_its_cap_whatever_the_header_said(tmp_path, monkeypatch):
    monkeypatch.setattr(fetching, "MAX_MEMBER_BYTES", 1 << 20)
    budget = fetching._Budget("a.tar.gz")
    with open("/dev/zero", "rb") as zeros, pytest.raises(DatasetError, match=re.escape(
            "a.tar.gz: refusing archive member 'm.obj': more than 1048576 bytes (1 MiB) per file")):
        budget.copy(zeros, tmp_path / "m.obj", "m.obj", "a.tar.gz")
    assert (tmp_path / "m.obj").stat().st_size == (1 << 20) + 1


def test_a_manifest_naming_files_outside_its_folder_does_not_verify(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps({"source": {}, "files": {"../../etc/passwd": "0"}}))
    assert verify(tmp_path) == (1, ["../../etc/passwd: not a path inside the folder"])
    (tmp_path / "manifest.json").write_text("[" * 10_000 + "]" * 10_000)
    count, problems = verify(tmp_path)
    assert count == 0 and "nested 10000 levels deep (at most 64)" in problems[0]


@pytest.mark.parametrize("make, message", [
    (lambda p: _fifo(p), "results.json: cannot read results file: it is a FIFO, not a regular file"),
    (lambda p: p.symlink_to("/dev/zero"), "results.json: cannot read results file: it is a character device"),
    (lambda p: p.write_text("[" * 100_000 + "]" * 100_000), "results.json:1:1: not a toolbox results file "
                                                             "(nested 100000 levels deep)"),
], ids=["fifo", "dev-zero", "nested"])
def test_the_report_command_reads_results_within_bounds(tmp_path, capsys, make, message):
    from toolbox.report.__main__ import main as report_main

    make(tmp_path / "results.json")
    assert _finishes(report_main, [str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and not (tmp_path / "index.html").exists()
