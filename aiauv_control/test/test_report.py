"""Report of a synthetic recording written with the project's own writer (write_msg)."""
import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Twist, WrenchStamped
from nav_msgs.msg import Odometry
from PIL import Image, ImageChops
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from aiauv_allocation.allocation import Allocator
from aiauv_control.tools.report.recording import make_report
from aiauv_control.tools.report.vehicle import scenario_changes
from aiauv_description import recording as rec
from aiauv_description.model import build_model
from aiauv_description.recording import read_metadata
from aiauv_description.thrusters import thruster_configuration

ROOT = Path(__file__).resolve().parents[2]
DT = 0.1
N = 300                       # 30 s
YAW_OFFSET = 0.1              # rad, true = reference rotated by Rz(0.1) in the body frame
X_OFFSET = 0.02               # m
JOINTS = [f'joint_{i}' for i in range(1, 9)]
THRUSTERS = [f'thruster_{i}' for i in range(1, 8)]


def _stamp(msg, ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


def _yaw_quat(psi):
    return 0.0, 0.0, math.sin(psi / 2), math.cos(psi / 2)


def _write(path, topics='all', demand_n=None):
    """The synthetic recording; ``demand_n``: also a desired wrench ``control/wrench`` that
    asks ``demand_n`` newtons of every thruster at the recorded joint angles; returns the peak
    of what the allocator would command for it without the limit."""
    r = rec.McapRecorder(path, metadata={
        'scenario': {'shape': 'c_shape', 'law': 'gsta', 'metrics.transient_s': '5',
                     'reference': json.dumps({'changes': [{'t': 10.0, 'x': 1.0}]})},
        'seed': {'seed': '1'}, 'provenance': rec.collect_provenance()})
    am, peaks = None, []
    if demand_n is not None:
        am = build_model()
        alloc = Allocator(am, method='pinv_rank', max_thrust=1e9)   # the allocator, no limit
    for k in range(N):
        ns = int(round(k * DT * 1e9))
        t = k * DT
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(ns, 1_000_000_000)
        r.write_msg('/clock', c, ns)
        psi_d = 0.02 * t
        gt = _stamp(Odometry(), ns)
        gt.pose.pose.position.x, gt.pose.pose.position.z = 0.05 * t + X_OFFSET, -1.0
        (gt.pose.pose.orientation.x, gt.pose.pose.orientation.y, gt.pose.pose.orientation.z,
         gt.pose.pose.orientation.w) = _yaw_quat(psi_d + YAW_OFFSET)
        r.write_msg('/aiauv/ground_truth/odom', gt, ns)
        ref = MultiDOFJointTrajectory(joint_names=['base_link'])
        tr = Transform()
        tr.translation.x, tr.translation.z = 0.05 * t, -1.0
        tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w = _yaw_quat(psi_d)
        ref.points = [MultiDOFJointTrajectoryPoint(transforms=[tr], velocities=[Twist()],
                                                   accelerations=[Twist()])]
        _stamp(ref, ns)
        r.write_msg('/aiauv/reference', ref, ns)
        if topics != 'all':
            continue
        f = np.clip(70.0 * np.sin(0.3 * t + np.arange(7)), -50, 50)
        st = _stamp(JointState(name=THRUSTERS, effort=f.tolist()), ns)
        r.write_msg('/aiauv/thrusters/state', st, ns)
        cmd = _stamp(JointState(name=THRUSTERS, effort=(1.1 * f).tolist()), ns)
        r.write_msg('/aiauv/thrusters/command', cmd, ns)
        w = _stamp(WrenchStamped(), ns)
        w.wrench.force.x, w.wrench.torque.z = 0.5, -0.25
        r.write_msg('/aiauv/allocation/error', w, ns)
        est = _stamp(Odometry(), ns)
        est.pose.pose = gt.pose.pose
        est.pose.pose.position.y = 0.01
        r.write_msg('/aiauv/estimate/odom', est, ns)
        qd = [0.3 * math.sin(0.2 * t + i) for i in range(8)]
        js = _stamp(JointState(name=JOINTS, position=[q + 0.01 for q in qd],
                               velocity=[0.0] * 8, effort=[0.0] * 8), ns)
        r.write_msg('/aiauv/joint_states', js, ns)
        if am is not None:
            tau = thruster_configuration(am, np.array(js.position)) @ np.full(7, demand_n)
            peaks.append(np.abs(alloc.allocate(tau, np.array(js.position)).f).max())
            dw = _stamp(WrenchStamped(), ns)
            (dw.wrench.force.x, dw.wrench.force.y, dw.wrench.force.z, dw.wrench.torque.x,
             dw.wrench.torque.y, dw.wrench.torque.z) = (float(v) for v in tau)
            r.write_msg('/aiauv/control/wrench', dw, ns)
        jr = _stamp(JointTrajectory(joint_names=JOINTS,
                                    points=[JointTrajectoryPoint(positions=qd)]), ns)
        r.write_msg('/aiauv/joint_reference', jr, ns)
        names = ['x', 'y', 'z', 'roll', 'pitch', 'yaw'] + JOINTS
        sig = _stamp(JointState(name=names, position=[0.01 * math.exp(-t)] * 14), ns)
        r.write_msg('/aiauv/control/sliding_surface', sig, ns)
    r.close()
    return max(peaks) if peaks else None


def test_report_full_recording(tmp_path):
    path = tmp_path / 'run.mcap'
    _write(path)
    out = tmp_path / 'report'
    m = make_report(str(path), str(out), animate=False)  # the GIF: below
    assert 'vehicle_3d.png' in m['figures'] and 'vehicle.gif' not in m['figures']
    assert not (out / 'vehicle.gif').exists()
    for f in ('pose.png', 'thrusters.png', 'allocation_error.png', 'estimator_error.png',
              'joints.png', 'sliding_surface.png'):
        assert (out / f).stat().st_size > 10_000, f
        assert (out / f).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    tr = m['tracking']
    assert m['transient_s'] == 5.0                       # from the scenario metadata
    assert tr['samples'] == N - 50
    assert tr['attitude_error_deg']['yaw']['rms'] == pytest.approx(5.7296, abs=1e-3)
    assert tr['attitude_error_deg']['roll']['max'] < 1e-6
    assert tr['position_error_m']['x']['rms'] == pytest.approx(X_OFFSET, abs=1e-9)
    assert tr['thrust']['peak_N'] == pytest.approx(50.0)
    assert tr['allocation_error']['fx']['rms'] == pytest.approx(0.5)
    assert tr['allocation_error']['tz']['max'] == pytest.approx(0.25)
    assert m['estimation']['position_error_m']['y']['rms'] == pytest.approx(0.01)
    assert all(v['rms'] == pytest.approx(math.degrees(0.01)) for v in
               m['joint_error_deg'].values())
    assert json.loads((out / 'metrics.json').read_text()) == json.loads(json.dumps(m))
    md = (out / 'report.md').read_text()
    assert '| shape | `c_shape` |' in md and '](pose.png)' in md and '](thrusters.png)' in md
    assert '| yaw | 5.73 |' in md


def test_report_with_topics_absent(tmp_path):
    path = tmp_path / 'partial.mcap'
    _write(path, topics='pose only')
    m = make_report(str(path), str(tmp_path / 'r'), transient_s=0.0)
    assert m['figures'] == ['pose.png']
    assert m['tracking']['samples'] == N and 'thrust' not in m['tracking']
    md = (tmp_path / 'r' / 'report.md').read_text()
    assert '/aiauv/thrusters/state` absent' in md


def test_report_script(tmp_path):
    path = tmp_path / 'run.mcap'
    _write(path, topics='pose only')
    p = subprocess.run(['bash', str(ROOT / 'scripts' / 'report.sh'), str(path), '--out',
                        str(tmp_path / 'o')], capture_output=True, text=True, timeout=120,
                       env=os.environ.copy())
    assert p.returncode == 0, p.stderr
    assert (tmp_path / 'o' / 'report.md').is_file() and (tmp_path / 'o' / 'pose.png').is_file()
    p = subprocess.run(['bash', str(ROOT / 'scripts' / 'report.sh'), str(tmp_path / 'no.mcap')],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and 'no such file' in p.stderr


def test_report_unconstrained_thrust_exceeds_the_limit_the_produced_cannot(tmp_path):
    """The desired wrench needs 60 N of every thruster (or the minimum-norm equivalent): the
    report's unconstrained peak says so, while the produced thrust (clipped) stays at 50 N.
    Also: the change window of the scenario metadata."""
    path = tmp_path / 'run.mcap'
    expected = _write(path, demand_n=60.0)
    m = make_report(str(path), str(tmp_path / 'r'), animate=False)
    tr = m['tracking']
    assert tr['thrust']['peak_N'] == pytest.approx(50.0)
    un = tr['unconstrained_thrust']
    assert un['peak_N'] == pytest.approx(expected, rel=1e-9) and expected > 50.0
    assert un['over_limit_tick_fraction'] == 1.0
    w = tr['windows'][0]                       # 10-60 s; the recording ends at 29.9 s
    assert (w['t_change'], w['t_stop'], w['complete']) == (10.0, 60.0, False)
    assert m['ekf_outliers'] is None
    md = (tmp_path / 'r' / 'report.md').read_text()
    assert 'Unconstrained thrust' in md and f"peak {un['peak_N']:.4g} N" in md
    assert '## Around the reference changes' in md and 'No EKF in this run' in md


@pytest.mark.slow   # ~8 s of matplotlib (the GIF's 120 frames and six 3D panels)
def test_report_pictures_of_the_vehicle(tmp_path):
    """The 3D shape figure at the scenario's change times and the animation: a GIF of several
    frames, a few hundred kB, whose frames change as the vehicle moves; scenario.yaml beside
    the recording gives the change times, else the recording's metadata."""
    path = tmp_path / 'run.mcap'
    _write(path)
    out = tmp_path / 'r1'
    m = make_report(str(path), str(out))
    assert m['vehicle_snapshots_s'] == pytest.approx([0.0, 10.0, (N - 1) * DT])  # metadata
    png = (out / 'vehicle_3d.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 20_000
    gif = out / 'vehicle.gif'
    assert gif.read_bytes()[:6] in (b'GIF87a', b'GIF89a')
    assert gif.stat().st_size < 3_000_000
    with Image.open(gif) as im:
        assert im.n_frames >= 20
        im.seek(0)
        first = im.convert('RGB')
        im.seek(im.n_frames - 1)
        last = im.convert('RGB')
    assert ImageChops.difference(first, last).getbbox() is not None   # the vehicle moved
    assert m['animation']['bytes'] == gif.stat().st_size
    md = (out / 'report.md').read_text()
    assert '](vehicle_3d.png)' in md and '](vehicle.gif)' in md
    # scenario.yaml beside the recording wins over the metadata
    (tmp_path / 'scenario.yaml').write_text(
        'scenario:\n  reference:\n    changes:\n'
        '      - {t: 20.0, z: -1.2}\n      - {t: 5.0, x: 1.0}\n')
    assert scenario_changes(path, read_metadata(path)) == [5.0, 20.0]
