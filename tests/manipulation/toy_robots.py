"""Robot models the tests write themselves: a serial arm with joints about x, y and a tilted
axis, a prismatic joint, fixed links between joints and every URDF collision shape; and the
same arm in SDFormat with a joint frame that differs from its child link's frame."""

from __future__ import annotations

from pathlib import Path

TOY_URDF = """<?xml version="1.0"?>
<robot name="toy_arm">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1">
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision>
  </link>
  <link name="l1_bracket">
    <collision><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.06 0.05"/></geometry></collision>
  </link>
  <link name="l2">
    <collision><origin xyz="0.12 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.03" length="0.24"/></geometry></collision>
  </link>
  <link name="l3">
    <collision><origin xyz="0 0 0.05"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="l4">
    <collision><origin xyz="0.04 0 0"/><geometry><box size="0.08 0.03 0.03"/></geometry></collision>
  </link>
  <link name="finger">
    <collision><geometry><box size="0.02 0.02 0.06"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1.5"/>
  </joint>
  <joint name="bracket" type="fixed">
    <parent link="l1"/><child link="l1_bracket"/><origin xyz="0 0 0.3" rpy="0.1 0 0.2"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1_bracket"/><child link="l2"/><origin xyz="0.1 0 0" rpy="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="10" velocity="1.5"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/><origin xyz="0.24 0 0" rpy="0.4 -0.2 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="2.0"/>
  </joint>
  <joint name="j4" type="prismatic">
    <parent link="l3"/><child link="l4"/><origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.15" effort="10" velocity="0.5"/>
  </joint>
  <joint name="finger_joint" type="prismatic">
    <parent link="l4"/><child link="finger"/><origin xyz="0.08 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l4"/><child link="tool"/><origin xyz="0.1 0 0"/>
  </joint>
</robot>
"""

TOY_SDF = """<?xml version="1.0"?>
<sdf version="1.9">
  <model name="toy_sdf_arm">
    <link name="base"><collision name="c"><geometry><box><size>0.2 0.2 0.1</size></box></geometry></collision></link>
    <link name="upper">
      <pose>0 0 0.2 0 0 0</pose>
      <collision name="c"><pose>0 0 0.1 0 0 0</pose><geometry><capsule><radius>0.03</radius><length>0.2</length></capsule></geometry></collision>
    </link>
    <link name="fore">
      <pose>0 0 0.45 0 0 0</pose>
      <collision name="c"><pose>0.1 0 0 0 1.5708 0</pose><geometry><cylinder><radius>0.025</radius><length>0.2</length></cylinder></geometry></collision>
    </link>
    <joint name="shoulder" type="revolute">
      <parent>base</parent><child>upper</child>
      <pose relative_to="base">0 0 0.05 0 0 0.5</pose>
      <axis><xyz expressed_in="__model__">0 0 1</xyz><limit><lower>-2</lower><upper>2</upper></limit></axis>
    </joint>
    <joint name="elbow" type="revolute">
      <parent>upper</parent><child>fore</child>
      <pose relative_to="upper">0 0 0.22 0.3 0 0</pose>
      <axis><xyz>0 1 0</xyz><limit><lower>-2</lower><upper>2</upper></limit></axis>
    </joint>
  </model>
</sdf>
"""


def write_toy_robots(folder: Path) -> tuple[Path, Path]:
    """Write the toy URDF and SDFormat arms into ``folder``; return their paths."""
    urdf, sdf = folder / "toy_arm.urdf", folder / "toy_arm.sdf"
    urdf.write_text(TOY_URDF)
    sdf.write_text(TOY_SDF)
    return urdf, sdf
