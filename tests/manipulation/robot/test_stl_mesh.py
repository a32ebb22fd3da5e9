"""STL collision meshes: converted once to OBJ (cached by content), their hull in Drake equals
the mesh's, and a bad file is one located line; the MotionBenchMaker UR5's mesh model builds
when it has been fetched."""

from __future__ import annotations

import itertools
import os
import struct
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from pydrake.geometry import Mesh, Role

from tests.test_files_bounded import SCENARIO
from toolbox.domain import ConfigError
from toolbox.manipulation.robot import drake_urdf, stl_mesh
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.manipulation.robot.model_values import robot_problem
from toolbox.manipulation.robot.plant import build_robot_diagram
from toolbox.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[3]
HALF = np.array([0.1, 0.15, 0.2])
CENTER = np.array([0.3, -0.2, 0.5])
CORNERS = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch) -> Path:
    """A converted-mesh cache of the test's own."""
    folder = tmp_path / "mesh-cache"
    monkeypatch.setattr(stl_mesh, "cache_folder", lambda: folder)
    return folder


def _box_triangles() -> np.ndarray:
    """The 12 triangles of the box ``CENTER ± HALF``, ``(12, 3, 3)``."""
    triangles = []
    for axis, sign in itertools.product(range(3), (-1, 1)):
        face = CORNERS[CORNERS[:, axis] == sign]  # 4 corners: in turn round the face
        u, v = [a for a in range(3) if a != axis]
        a, b, c, d = face[np.argsort(np.arctan2(face[:, v], face[:, u]))]
        triangles += [(a, b, c), (a, c, d)]
    return CENTER + np.array(triangles) * HALF


def write_binary_stl(path: Path, triangles: np.ndarray) -> Path:
    records = [struct.pack("<12fH", 0, 0, 0, *t.ravel(), 0) for t in triangles]
    path.write_bytes(b"box".ljust(80, b" ") + struct.pack("<I", len(triangles)) + b"".join(records))
    return path


def write_ascii_stl(path: Path, triangles: np.ndarray) -> Path:
    facets = "".join("facet normal 0 0 0\n outer loop\n"
                     + "".join(f"  vertex {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in t)
                     + " endloop\nendfacet\n" for t in triangles)
    path.write_text(f"solid box\n{facets}endsolid box\n")
    return path


def write_ascii_stl_in_two_solids(path: Path, triangles: np.ndarray) -> Path:
    write_ascii_stl(path, triangles[:5])
    first = path.read_text()
    write_ascii_stl(path, triangles[5:])
    path.write_text(first + path.read_text().replace("solid box", "solid lid"))
    return path


def write_urdf(folder: Path, mesh: str, name: str = "box.urdf") -> Path:
    path = folder / name
    path.write_text(f"""<?xml version="1.0"?>
<robot name="boxed">
  <link name="part">
    <visual><geometry><mesh filename="{mesh}"/></geometry><material name="nowhere"/></visual>
    <collision><geometry><mesh filename="{mesh}"/></geometry></collision>
  </link>
  <link name="base"/>
  <joint name="turn" type="revolute">
    <parent link="base"/><child link="part"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
""")
    return path


def _robot(urdf: Path) -> RobotConfig:
    return RobotConfig(model=str(urdf), base_link="base", tool_frame=None)


def _collision_shapes(diagram, body_name: str):
    plant = diagram.plant()
    inspector = diagram.scene_graph().model_inspector()
    body = plant.GetBodyByName(body_name)
    return [inspector.GetShape(g) for g in plant.GetCollisionGeometriesForBody(body)]


SPHERE_SDF = """<sdf version="1.9"><model name="probe"><static>true</static><link name="l">
<pose>{x} {y} {z} 0 0 0</pose><collision name="c"><geometry><sphere><radius>0.05</radius>
</sphere></geometry></collision></link></model></sdf>"""


@pytest.mark.parametrize("write", [write_binary_stl, write_ascii_stl, write_ascii_stl_in_two_solids],
                         ids=["binary", "ascii", "ascii-two-solids"])
def test_an_stl_box_becomes_its_hull_in_drake(tmp_path, write, cache):
    write(tmp_path / "box.stl", _box_triangles())
    probe = CENTER + [0.6, 0.0, 0.0]
    diagram, _ = build_robot_diagram(SPHERE_SDF.format(x=probe[0], y=probe[1], z=probe[2]),
                                     _robot(write_urdf(tmp_path, "box.stl")))
    (shape,) = _collision_shapes(diagram, "part")
    assert isinstance(shape, Mesh) and Path(shape.source().path()).parent == cache
    hull = shape.GetConvexHull()
    vertices = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    assert len(vertices) == 8
    expected = CENTER + CORNERS * HALF
    for corner in expected:  # float32 in the binary file
        assert np.min(np.linalg.norm(vertices - corner, axis=1)) < 1e-6, corner
    # the plant's proximity query sees the hull: a sphere 0.6 m from the centre along x
    context = diagram.CreateDefaultContext()
    query = diagram.scene_graph().get_query_output_port().Eval(
        diagram.scene_graph().GetMyContextFromRoot(context))
    (pair,) = query.ComputeSignedDistancePairwiseClosestPoints()
    assert pair.distance == pytest.approx(0.6 - HALF[0] - 0.05, abs=1e-6)


def test_a_second_load_converts_nothing(tmp_path, cache):
    write_binary_stl(tmp_path / "box.stl", _box_triangles())
    robot = _robot(write_urdf(tmp_path, "box.stl"))
    before = stl_mesh.conversions
    build_robot_diagram(None, robot)
    assert stl_mesh.conversions == before + 1 and len(list(cache.glob("*.obj"))) == 1
    build_robot_diagram(None, robot)  # this process remembers the file
    stl_mesh._digest.cache_clear()
    build_robot_diagram(None, robot)  # another process: found on disk by its content hash
    assert stl_mesh.conversions == before + 1
    write_binary_stl(tmp_path / "box.stl", _box_triangles()[::-1])  # new content: converted again
    build_robot_diagram(None, robot)
    assert stl_mesh.conversions == before + 2 and len(list(cache.glob("*.obj"))) == 2
    assert not list(cache.glob(".*"))  # no temporary file left behind


def _corrupt(tmp_path: Path, data: bytes) -> str:
    """The one line a URDF whose collision mesh holds ``data`` is refused with."""
    (tmp_path / "meshes").mkdir(exist_ok=True)
    (tmp_path / "meshes" / "bad.stl").write_bytes(data)
    urdf = write_urdf(tmp_path, "meshes/bad.stl")
    with pytest.raises(ConfigError) as error:
        build_robot_diagram(None, _robot(urdf))
    assert error.value.loc == ("robot", "model")
    message = str(error.value)
    assert len(message.splitlines()) == 1 and "Traceback" not in message
    assert message.startswith(f"{urdf}:5: collision mesh {tmp_path}/meshes/bad.stl: "), message
    assert robot_problem(_robot(urdf)) == f"model: {message}"  # the scenario's check says the same
    return message


def test_a_corrupt_stl_is_one_line_naming_the_urdf_and_the_mesh(tmp_path):
    good = write_binary_stl(tmp_path / "good.stl", _box_triangles()).read_bytes()
    assert "do not make a binary STL (its header counts 12 triangles, 84 + 50 x 12 bytes) and it " \
           "does not start with 'solid'" in _corrupt(tmp_path, good[:-7])
    ascii_box = write_ascii_stl(tmp_path / "a.stl", _box_triangles()).read_text()
    assert "not a readable STL file" in _corrupt(tmp_path, ascii_box.replace("vertex ", "vertex x", 1).encode())
    assert "not a readable STL file (cannot reshape" in _corrupt(
        tmp_path, ascii_box.replace("vertex ", "vertex\n", 1).encode())
    assert "not a readable STL file (12 facets, but 39 vertices could be read, not 36)" in _corrupt(
        tmp_path, ascii_box.replace(" endloop", "  vertex 0 0 0\n" * 3 + " endloop", 1).encode())
    assert "the STL file has no triangles" in _corrupt(tmp_path, b"solid empty\nendsolid empty\n")
    nan_box = _box_triangles()
    nan_box[3, 1, 2] = np.nan
    assert "triangle 4: vertex" in _corrupt(tmp_path, write_binary_stl(tmp_path / "n.stl", nan_box).read_bytes())


def test_an_stl_is_bounded_in_triangles_and_bytes(tmp_path, monkeypatch):
    box = write_binary_stl(tmp_path / "box.stl", _box_triangles()).read_bytes()
    monkeypatch.setattr(stl_mesh, "MAX_STL_TRIANGLES", 11)
    assert "the STL file has 12 triangles; a mesh has at most 11" in _corrupt(tmp_path, box)
    monkeypatch.setattr(stl_mesh, "MAX_STL_BYTES", len(box) - 1)
    assert f"STL mesh is larger than {len(box) - 1} bytes" in _corrupt(tmp_path, box)


def test_an_stl_outside_the_named_folders_is_not_read(tmp_path):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    write_binary_stl(outside / "box.stl", _box_triangles())
    (tmp_path / "robot").mkdir()
    urdf = write_urdf(tmp_path / "robot", "../elsewhere/box.stl")
    with pytest.raises(ConfigError, match="lies outside the URDF's folder and the robot's packages"):
        build_robot_diagram(None, _robot(urdf))
    robot = RobotConfig(model=str(urdf), base_link="base", tool_frame=None,
                        packages={"other": str(outside)})  # a package the scenario names: read
    assert len(_collision_shapes(build_robot_diagram(None, robot)[0], "part")) == 1


def test_a_dae_collision_mesh_says_what_to_do(tmp_path):
    (tmp_path / "part.dae").write_text("<COLLADA/>")
    problem = robot_problem(_robot(write_urdf(tmp_path, "part.dae")))
    assert problem == (f"model: {tmp_path}/box.urdf:5: collision mesh {tmp_path}/part.dae: Drake reads "
                       "collision meshes only as .obj, .vtk, .gltf (and the toolbox converts .stl in a "
                       "URDF); convert this file to .obj and name that in the model")
    with pytest.raises(ConfigError, match=r"part\.dae.*Convert that collision mesh to \.obj"):
        build_robot_diagram(None, _robot(tmp_path / "box.urdf"))  # built in code: Drake's line


def test_a_scenario_with_a_corrupt_stl_stops_in_one_line(tmp_path, cache):
    (tmp_path / "bad.stl").write_bytes(b"\0" * 100)
    path = tmp_path / "scenario.yaml"
    robot = f"  robot: {{model: {write_urdf(tmp_path, 'bad.stl').name}, base_link: base, tool_frame: null}}\n"
    path.write_text(SCENARIO.format(section=robot))
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    line = f"{tmp_path}/box.urdf:5: collision mesh {tmp_path}/bad.stl: not an STL file"
    assert len(str(error.value).splitlines()) == 1 and line in str(error.value)
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "toolbox.run", str(path), "--out", str(out)],
                            check=False, capture_output=True, text=True, cwd=ROOT, timeout=300,
                            env={**os.environ, "TOOLBOX_DATA": str(tmp_path / "data")})
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert line in result.stderr and not out.exists()


def test_an_undefined_colourless_material_is_defined_for_drake(tmp_path):
    write_binary_stl(tmp_path / "box.stl", _box_triangles())
    text = drake_urdf.urdf_for_drake(write_urdf(tmp_path, "box.stl"), {})
    root = ElementTree.fromstring(text.encode())
    (material,) = root.findall("material")
    assert material.get("name") == "nowhere"
    assert material.find("color").get("rgba") == drake_urdf.DEFAULT_RGBA
    visual, collision = root.iter("mesh")
    assert visual.get("filename") == (tmp_path / "box.stl").as_uri()  # visuals stay STL
    assert collision.get("filename").endswith(".obj")


def _ur5() -> RobotConfig:
    from toolbox.datasets import DatasetError, dataset_path

    try:
        dataset_path("motionbenchmaker")
    except DatasetError:  # not fetched on this machine
        pytest.skip("needs the MotionBenchMaker dataset: python -m toolbox.datasets fetch motionbenchmaker")
    return RobotConfig(model="dataset://motionbenchmaker/ur5/ur5.urdf",
                       packages={"meshes": "dataset://motionbenchmaker/ur5/meshes"},
                       base_link="offset_link", tool_frame=None)


def test_the_motionbenchmaker_ur5_mesh_model_builds_on_its_stl_meshes(cache):
    robot = _ur5()
    from toolbox.manipulation.robot.plant import resolve_arm_path

    urdf = ElementTree.parse(resolve_arm_path(robot)).getroot()
    with_stl = {link.get("name") for link in urdf.iter("link")
                for mesh in link.findall("collision/geometry/mesh")
                if mesh.get("filename").lower().endswith(".stl")}
    assert len(with_stl) == 17  # the arm's 7 links, the sensor, the gripper's base and 8 finger parts
    diagram, _ = build_robot_diagram(None, robot)
    for name in sorted(with_stl):
        shapes = _collision_shapes(diagram, name)
        assert shapes and all(isinstance(s, Mesh) and Path(s.source().path()).parent == cache
                              for s in shapes), name
    assert len(set(cache.glob("*.obj"))) == 13  # the distinct STL files
    inspector = diagram.scene_graph().model_inspector()
    assert len(inspector.GetAllGeometryIds(Role.kProximity)) >= len(with_stl)


def test_drake_s_error_in_a_rewritten_urdf_names_the_file_and_its_line(tmp_path):
    write_binary_stl(tmp_path / "box.stl", _box_triangles())
    urdf = write_urdf(tmp_path, "box.stl")
    urdf.write_text(urdf.read_text().replace('type="revolute"', 'type="bogus"'))
    with pytest.raises(ConfigError) as error:
        build_robot_diagram(None, _robot(urdf))
    assert f"{urdf}:8: error: Joint 'turn' has unrecognized type" in str(error.value) and "literal-string" not in str(error.value)
