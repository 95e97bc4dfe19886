"""URDF text from a vehicle spec, for RViz / robot_state_publisher users.

The URDF carries the rigid-body data only (URDF has no added mass); the free-flyer base is
implicit (``base_link`` is the root). Thrusters appear as fixed child frames ``thruster_j``
whose x axis is the thrust direction. Usage::

    python -m aiauv_description.urdf [vehicle.yaml] > eelume.urdf
"""
from __future__ import annotations

import argparse
import sys
from typing import Optional
from xml.sax.saxutils import escape

from .model import rotation_with_x
from .rotations import rot_to_euler
from .vehicle import VehicleSpec, load_vehicle

_AXIS_XYZ = {'x': '1 0 0', 'y': '0 1 0', 'z': '0 0 1'}


def _v(a) -> str:
    return ' '.join(f'{float(x):.12g}' for x in a)


def vehicle_to_urdf(spec: VehicleSpec) -> str:
    """URDF XML of the vehicle: one link per Table I link, revolute joints, thruster frames."""
    out = ['<?xml version="1.0"?>', f'<robot name="{escape(spec.name)}">',
           '  <material name="hull"><color rgba="0.9 0.75 0.1 1"/></material>']
    names = ['base_link'] + [lk.name for lk in spec.links[1:]]
    for name, lk in zip(names, spec.links):
        I = lk.inertia_cg
        out += [
            f'  <link name="{name}">',
            '    <inertial>',
            f'      <origin xyz="{_v(lk.cg)}" rpy="0 0 0"/>',
            f'      <mass value="{lk.mass:.12g}"/>',
            f'      <inertia ixx="{I[0, 0]:.12g}" ixy="0" ixz="0" iyy="{I[1, 1]:.12g}" iyz="0" '
            f'izz="{I[2, 2]:.12g}"/>',
            '    </inertial>',
            '    <visual>',
            # URDF cylinders lie along z: rotate by +90 deg about y to lie along the link's x.
            f'      <origin xyz="{_v(lk.centre)}" rpy="0 1.5707963 0"/>',
            (f'      <geometry><cylinder radius="{lk.radius:.12g}" '
             f'length="{lk.length:.12g}"/></geometry>'),
            '      <material name="hull"/>',
            '    </visual>',
            '    <collision>',
            f'      <origin xyz="{_v(lk.centre)}" rpy="0 1.5707963 0"/>',
            (f'      <geometry><cylinder radius="{lk.radius:.12g}" '
             f'length="{lk.length:.12g}"/></geometry>'),
            '    </collision>',
            '  </link>']
    for jt in spec.joints:
        out += [
            f'  <joint name="{jt.name}" type="revolute">',
            f'    <parent link="{names[jt.parent]}"/>',
            f'    <child link="{names[jt.child]}"/>',
            f'    <origin xyz="{_v(jt.placement)}" rpy="0 0 0"/>',
            f'    <axis xyz="{_AXIS_XYZ[jt.axis]}"/>',
            (f'    <limit lower="{jt.lower:.12g}" upper="{jt.upper:.12g}" '
             'effort="1000" velocity="10"/>'),
            '  </joint>']
    for th in spec.thrusters:
        rpy = rot_to_euler(rotation_with_x(th.direction))
        out += [
            f'  <link name="{th.name}"/>',
            f'  <joint name="{th.name}_mount" type="fixed">',
            f'    <parent link="{names[th.link]}"/>',
            f'    <child link="{th.name}"/>',
            f'    <origin xyz="{_v(th.position)}" rpy="{_v(rpy)}"/>',
            '  </joint>']
    out.append('</robot>')
    return '\n'.join(out) + '\n'


def main(argv: Optional[list] = None) -> int:
    """Print the URDF of a vehicle file (default: the paper's Eelume)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('vehicle_file', nargs='?', default=None)
    ap.add_argument('-o', '--output', default='-')
    ns, _ = ap.parse_known_args(argv)
    text = vehicle_to_urdf(load_vehicle(ns.vehicle_file))
    if ns.output == '-':
        sys.stdout.write(text)
    else:
        with open(ns.output, 'w') as f:
            f.write(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
