"""The arm as a recording draws it: a body with heavy visual meshes from its collision geometry,
a mesh without usable materials from a compact copy in the model's colour, textures kept."""

from pathlib import Path

import pytest
from pydrake.geometry import Mesh, Role
from pydrake.planning import RobotDiagramBuilder

from toolbox.manipulation.report import arm_drawing
from toolbox.manipulation.report.arm_drawing import (
    compact_obj,
    hull_obj,
    names_missing_texture,
    simplify_arm,
)
from toolbox.manipulation.robot.config import RobotConfig
from toolbox.manipulation.robot.plant import add_arm_and_scene

CUBE_OBJ = """mtllib {mtl}
o cube
v -0.05 -0.05 -0.05
v 0.05 -0.05 -0.05
v 0.05 0.05 -0.05
v -0.05 0.05 -0.05
v -0.05 -0.05 0.05
v 0.05 -0.05 0.05
v 0.05 0.05 0.05
v -0.05 0.05 0.05
usemtl skin
f 1 2 3 4
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
"""


def _drawn_arm(tmp_path, visuals: dict[str, str], collision: str | None = None):
    """A two-link arm whose links ``base`` and ``upper`` show the OBJ files ``visuals`` names
    (in blue) and collide as a box (or as the mesh ``collision``), after :func:`simplify_arm`;
    returns ``drawn(body)``: its illustration geometries ``[(shape, colour)]``, and the folder."""
    def link(name, mesh, z):
        shape = (f"<mesh><uri>{tmp_path / collision}</uri></mesh>" if collision
                 else "<box><size>0.1 0.1 0.1</size></box>")
        return (f'<link name="{name}"><pose>0 0 {z} 0 0 0</pose>'
                f'<visual name="v"><geometry><mesh><uri>{tmp_path / mesh}</uri></mesh></geometry>'
                f'<material><diffuse>0.2 0.4 0.6 1</diffuse></material></visual>'
                f'<collision name="c"><geometry>{shape}</geometry></collision></link>')

    (tmp_path / "arm.sdf").write_text(
        '<?xml version="1.0"?><sdf version="1.9"><model name="drawn">'
        + link("base", visuals["base"], 0.0) + link("upper", visuals["upper"], 0.3)
        + '<joint name="j" type="revolute"><parent>base</parent><child>upper</child>'
          '<axis><xyz>0 0 1</xyz><limit><lower>-2</lower><upper>2</upper></limit></axis></joint>'
          '</model></sdf>')
    builder = RobotDiagramBuilder(time_step=0.0)
    plant, scene_graph = builder.plant(), builder.scene_graph()
    arm = add_arm_and_scene(plant, None, RobotConfig(model=str(tmp_path / "arm.sdf"),
                                                     base_link="base", tool_frame=None))
    plant.Finalize()
    folder = tmp_path / "copies"
    folder.mkdir()
    simplify_arm(plant, scene_graph, arm, folder)
    inspector = scene_graph.model_inspector()

    def drawn(body):
        frame = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(body, arm).index())
        out = []
        for g in inspector.GetGeometries(frame, Role.kIllustration):
            c = inspector.GetIllustrationProperties(g).GetProperty("phong", "diffuse")
            out.append((inspector.GetShape(g), (c.r(), c.g(), c.b())))
        return out

    return drawn, folder


def test_a_mesh_whose_material_names_a_missing_texture_is_drawn_in_its_colour(tmp_path):
    """Meshcat draws such a mesh black: the recording draws a copy without materials, in the
    model's colour; a mesh whose textures are there keeps its own."""
    (tmp_path / "lost.mtl").write_text("newmtl skin\nKd 0.8 0.8 0.8\nmap_Kd colors.png\n")
    (tmp_path / "kept.mtl").write_text("newmtl skin\nKd 0.8 0.8 0.8\nmap_Kd here.png\n")
    (tmp_path / "here.png").write_bytes(b"\x89PNG\r\n")
    (tmp_path / "lost.obj").write_text(CUBE_OBJ.format(mtl="lost.mtl"))
    (tmp_path / "kept.obj").write_text(CUBE_OBJ.format(mtl="kept.mtl"))
    (tmp_path / "bare.obj").write_text(CUBE_OBJ.format(mtl="absent.mtl"))
    assert names_missing_texture(tmp_path / "lost.obj")
    assert not names_missing_texture(tmp_path / "kept.obj")
    assert not names_missing_texture(tmp_path / "bare.obj")  # no materials: its own colour
    drawn, folder = _drawn_arm(tmp_path, {"base": "kept.obj", "upper": "lost.obj"})
    ((kept, _),) = drawn("base")
    assert Path(kept.source().path()) == tmp_path / "kept.obj"
    ((copy, colour),) = drawn("upper")
    assert isinstance(copy, Mesh) and Path(copy.source().path()).parent == folder
    assert "mtllib" not in Path(copy.source().path()).read_text()
    assert colour == pytest.approx((0.2, 0.4, 0.6))


def test_a_body_with_heavy_visual_meshes_is_drawn_from_its_collision_geometry(tmp_path, monkeypatch):
    (tmp_path / "kept.mtl").write_text("newmtl skin\nKd 0.8 0.8 0.8\nmap_Kd here.png\n")
    (tmp_path / "here.png").write_bytes(b"\x89PNG\r\n")
    (tmp_path / "heavy.obj").write_text(CUBE_OBJ.format(mtl="kept.mtl") + "# padding\n" * 50)
    (tmp_path / "light.obj").write_text(CUBE_OBJ.format(mtl="kept.mtl"))
    (tmp_path / "hull.obj").write_text(CUBE_OBJ.format(mtl="kept.mtl"))
    limit = max((tmp_path / "light.obj").stat().st_size, len(compact_obj(tmp_path / "hull.obj")))
    monkeypatch.setattr(arm_drawing, "MAX_VISUAL_MESH_BYTES", limit)  # the collision copy fits
    drawn, folder = _drawn_arm(tmp_path, {"base": "light.obj", "upper": "heavy.obj"}, collision="hull.obj")
    ((light, _),) = drawn("base")
    assert Path(light.source().path()) == tmp_path / "light.obj"  # not over the limit: kept
    ((hull, colour),) = drawn("upper")
    text = Path(hull.source().path()).read_text()
    assert Path(hull.source().path()).parent == folder and text == compact_obj(tmp_path / "hull.obj")
    assert colour == pytest.approx((0.2, 0.4, 0.6))  # the model's colour of the body


def test_a_compact_obj_keeps_vertices_and_triangles_only(tmp_path):
    (tmp_path / "m.obj").write_text(
        "mtllib m.mtl\no part\nv 0.123456 -0.000001 1\nv 1.00004 2 3\nv 0 1 0\nv 1 1 1\n"
        "vn 0 0 1\nvt 0.5 0.5\nusemtl skin\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 -2 -3\n")
    assert compact_obj(tmp_path / "m.obj") == (
        "v 0.1235 0 1\nv 1 2 3\nv 0 1 0\nv 1 1 1\n"
        "f 1 2 3\nf 1 3 4\nf 4 3 2\n")


def test_a_collision_mesh_too_heavy_to_draw_is_drawn_as_its_convex_hull(tmp_path, monkeypatch):
    """What Drake's collision queries use for a mesh: its hull, outward-facing."""
    import numpy as np

    corners = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    inside = [(0.5, 0.5, 0.5), (0.2, 0.7, 0.4)]
    text = "".join(f"v {x} {y} {z}\n" for x, y, z in corners + inside) + "f 1 2 9\nf 9 10 3\n"
    hull = hull_obj(text)
    vertices = np.array([[float(w) for w in line.split()[1:]] for line in hull.splitlines() if line.startswith("v ")])
    faces = [[int(w) - 1 for w in line.split()[1:]] for line in hull.splitlines() if line.startswith("f ")]
    assert sorted(map(tuple, vertices)) == sorted(corners) and len(faces) == 12
    for a, b, c in faces:  # every normal points away from the centre
        normal = np.cross(vertices[b] - vertices[a], vertices[c] - vertices[a])
        assert np.dot(normal, vertices[a] - vertices.mean(axis=0)) > 0
    (tmp_path / "kept.mtl").write_text("newmtl skin\nKd 0.8 0.8 0.8\nmap_Kd here.png\n")
    (tmp_path / "here.png").write_bytes(b"\x89PNG\r\n")
    (tmp_path / "heavy.obj").write_text(CUBE_OBJ.format(mtl="kept.mtl") + "# padding\n" * 50)
    (tmp_path / "light.obj").write_text(CUBE_OBJ.format(mtl="kept.mtl"))
    (tmp_path / "hull.obj").write_text(CUBE_OBJ.format(mtl="kept.mtl"))
    monkeypatch.setattr(arm_drawing, "MAX_VISUAL_MESH_BYTES", 10)  # every copy is over it
    drawn, _ = _drawn_arm(tmp_path, {"base": "light.obj", "upper": "heavy.obj"}, collision="hull.obj")
    ((drawn_hull, _),) = drawn("upper")
    assert Path(drawn_hull.source().path()).read_text() == hull_obj(compact_obj(tmp_path / "hull.obj"))
