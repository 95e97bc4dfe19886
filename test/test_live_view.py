"""The live view of a running lockstep pipeline (``run_pipeline.sh --view``): a Foxglove client
gets the advertised channels with their ROS 2 schemas and decodes the CDR it receives, and a
client that subscribes and then stops reading does not stall the run, which keeps its speed
and records exactly what a run without a view records."""
from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from aiauv_control.tools.bench import lockstep_factor
from aiauv_control.tools.pipeline import Pipeline, resolve_scenario, build_parser
from aiauv_control.tools.view_client import ViewClient
from aiauv_description.recording import read_topics

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DURATION = 30.0   # s simulated: three progress lines (10, 20, 30 s) for the speed


def _run(out: Path, view: bool, clients=()):
    sc = resolve_scenario(build_parser().parse_args(['--duration', f'{DURATION:g}']))
    out.mkdir(parents=True)
    pipe = Pipeline(sc, 'lockstep', out, quiet=True, view_port=0 if view else None)
    started = []
    if clients:
        # the live view prints its port (port 0: any free one) once it listens
        import threading

        def attach():
            log = out / 'logs' / 'live_view.log'
            t0 = time.monotonic()
            while time.monotonic() - t0 < 60:
                m = re.search(r'ws://[\d.]+:(\d+)', log.read_text() if log.exists() else '')
                if m:
                    for kw in clients:
                        started.append(ViewClient(f'ws://127.0.0.1:{m.group(1)}', **kw).start())
                    return
                time.sleep(0.1)
        threading.Thread(target=attach, daemon=True).start()
    code = pipe.run()
    for c in started:
        c.stop()
    return code, lockstep_factor(out / 'logs' / 'plant.log')[2], started


def test_live_view_serves_the_run_and_a_stalled_viewer_costs_nothing(tmp_path):
    code0, base, _ = _run(tmp_path / 'base', view=False)
    assert code0 == 0
    # min_channels: the run's 14 topics appear in the graph within a second or two
    code, with_view, (reader, stalled) = _run(
        tmp_path / 'view', view=True,
        clients=[dict(read=True, min_channels=10), dict(read=False, min_channels=10)])
    assert code == 0, (tmp_path / 'view' / 'logs' / 'live_view.log').read_text()
    assert reader.error is None and stalled.error is None, (reader.error, stalled.error)
    print({k: len(v) for k, v in reader.messages.items()}, base, with_view)

    # channels: the run's topics, each with its ROS 2 schema; CDR messages that decode
    topics = {c['topic']: c for c in reader.channels.values()}
    for t in ('/aiauv/ground_truth/odom', '/aiauv/joint_states', '/aiauv/reference',
              '/aiauv/thrusters/state', '/aiauv/control/sliding_surface', '/diagnostics'):
        assert t in topics, sorted(topics)
        assert topics[t]['encoding'] == 'cdr' and topics[t]['schemaEncoding'] == 'ros2msg'
    from mcap_ros2.decoder import DecoderFactory
    from mcap.records import Schema
    factory = DecoderFactory()
    odom = topics['/aiauv/ground_truth/odom']
    dec = factory.decoder_for('cdr', Schema(id=1, name=odom['schemaName'], encoding='ros2msg',
                                            data=odom['schema'].encode()))
    got = reader.messages.get('/aiauv/ground_truth/odom', [])
    assert len(got) >= 10, {k: len(v) for k, v in reader.messages.items()}
    stamps = []
    for log_time, payload in got:
        msg = dec(payload)
        t = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        assert msg.header.frame_id == 'world' and msg.child_frame_id == 'base_link'
        assert log_time == t            # log time = the stamp: Foxglove's clock is sim time
        assert -5.0 < msg.pose.pose.position.z < 0.0   # under water
        stamps.append(t)
    assert stamps == sorted(stamps) and stamps[-1] - stamps[0] > 5e9  # followed the run
    assert sum(len(v) for v in reader.messages.values()) > 5 * len(topics)

    # the stalled viewer did not stall the run: same speed within the machine's noise
    assert with_view > 0.6 * base, f'{with_view:.2f}x with a view vs {base:.2f}x without'
    # and --view did not change the recording
    a = read_topics(tmp_path / 'base' / 'run.mcap', raw=True)
    b = read_topics(tmp_path / 'view' / 'run.mcap', raw=True)
    assert set(a) == set(b)
    for t in a:
        if t != '/diagnostics':   # its counters come from wall-clock timers
            assert [m.msg for m in a[t]] == [m.msg for m in b[t]], t
