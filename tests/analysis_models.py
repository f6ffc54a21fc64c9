"""Hand-written arms shared by the analysis tests."""

from __future__ import annotations


def pendulum_urdf(m: float = 1.3, lc: float = 0.4, inertia: float = 0.05, k: float = 2.0, q0: float = -1.2) -> str:
    """A one-joint arm written by hand: angle from horizontal, gravity along world -z."""
    return f"""<?xml version="1.0"?>
<robot name="pendulum">
  <link name="world"/>
  <link name="base"/>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="base"/><origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
  </joint>
  <link name="rod">
    <inertial><origin xyz="{lc} 0 0"/><mass value="{m}"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/><child link="rod"/><axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="100" velocity="100"/>
  </joint>
  <gazebo reference="hinge"><springStiffness>{k}</springStiffness><springReference>{q0}</springReference></gazebo>
</robot>
"""
