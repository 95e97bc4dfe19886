"""Recovery of a killed recording (``scripts/recover.sh``, ``python -m aiauv_description.recording
recover IN [OUT]``): copy what a streaming reader reads into a properly finished file."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, Dict, Optional, Sequence

from mcap.writer import Writer

from .reader import StreamContents, iter_records
from .writer import COMPRESSION, ROSBAG2_METADATA_NAME


def _copy_metadata(w: Writer, records) -> None:
    """Metadata records, but rosbag2's (the writer adds its own)."""
    for m in records:
        if m.name != ROSBAG2_METADATA_NAME:
            w.add_metadata(m.name, dict(m.metadata))


def recover(in_path: os.PathLike | str, out_path: Optional[os.PathLike | str] = None,
            compression: str = 'zstd') -> Dict[str, Any]:
    """Rewrite a truncated (killed) recording with a full summary and index.

    Everything a streaming reader can read (schemas, channels, metadata, attachments and
    the messages of every complete chunk) is copied, record by record and byte for byte
    in the message data, into a new, properly finished file, so indexed readers (rosbags,
    ``ros2 bag info``) open it. A ``recovery`` metadata record says what happened.

    Parameters
    ----------
    in_path : path-like
        The damaged file.
    out_path : path-like, optional
        Where to write; default ``<stem>.recovered.mcap`` next to the input. May equal
        ``in_path`` (written to a temporary file first, then renamed over it).

    Returns
    -------
    dict
        ``{'messages': int, 'channels': int, 'truncated': bool, 'error': str, 'out': str}``.
    """
    in_path = Path(in_path)
    out_path = Path(out_path) if out_path is not None else in_path.with_name(
        in_path.stem + '.recovered.mcap')
    tmp = out_path.with_name(out_path.name + '.tmp')
    comp = COMPRESSION[compression]
    contents = StreamContents()
    schema_map: Dict[int, int] = {}
    channel_map: Dict[int, int] = {}
    n = 0
    with open(tmp, 'wb') as f:
        w = Writer(f, chunk_size=1024 * 1024, compression=comp)
        w.start(profile='ros2', library='aiauv_description.recording.recover (mcap)')
        written_meta = 0
        t_first: Optional[int] = None
        t_last: Optional[int] = None
        for rec in iter_records(in_path, contents):
            # metadata seen so far (they precede the messages in our files)
            _copy_metadata(w, contents.metadata[written_meta:])
            written_meta = len(contents.metadata)
            cid = channel_map.get(rec.channel_id)
            if cid is None:
                ch = contents.channels[rec.channel_id]
                if ch.schema_id not in schema_map:
                    s = contents.schemas[ch.schema_id]
                    schema_map[ch.schema_id] = w.register_schema(s.name, s.encoding, s.data)
                cid = channel_map[rec.channel_id] = w.register_channel(
                    ch.topic, ch.message_encoding, schema_map[ch.schema_id], dict(ch.metadata))
            w.add_message(cid, rec.log_time, rec.data, rec.publish_time, rec.sequence)
            t_first = rec.log_time if t_first is None else min(t_first, rec.log_time)
            t_last = rec.log_time if t_last is None else max(t_last, rec.log_time)
            n += 1
        _copy_metadata(w, contents.metadata[written_meta:])
        # channels that never got a message still belong in the file
        for old_id, ch in sorted(contents.channels.items()):
            if old_id not in channel_map:
                if ch.schema_id not in schema_map and ch.schema_id in contents.schemas:
                    s = contents.schemas[ch.schema_id]
                    schema_map[ch.schema_id] = w.register_schema(s.name, s.encoding, s.data)
                channel_map[old_id] = w.register_channel(
                    ch.topic, ch.message_encoding, schema_map.get(ch.schema_id, 0),
                    dict(ch.metadata))
        for a in contents.attachments:
            w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        w.add_metadata('recovery', {
            'source': str(in_path), 'truncated': str(contents.truncated).lower(),
            'error': contents.error, 'messages_recovered': str(n),
            'first_log_time_ns': str(t_first or 0), 'last_log_time_ns': str(t_last or 0)})
        w.finish()
    os.replace(tmp, out_path)
    return {'messages': n, 'channels': len(channel_map), 'truncated': contents.truncated,
            'error': contents.error, 'out': str(out_path)}


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m aiauv_description.recording recover IN [OUT]`` (scripts/recover.sh)."""
    p = argparse.ArgumentParser(prog='recover', description='Rewrite a killed or truncated '
                                'MCAP recording with a full summary and index.')
    p.add_argument('command', choices=['recover'])
    p.add_argument('input')
    p.add_argument('output', nargs='?')
    a = p.parse_args(argv)
    if not Path(a.input).is_file():
        print(f'error: {a.input}: no such file', file=sys.stderr)
        return 2
    r = recover(a.input, a.output)
    state = 'was truncated' if r['truncated'] else 'was complete'
    print(f"{a.input} {state} ({r['error'] or 'footer present'}); wrote {r['messages']} "
          f"messages on {r['channels']} channels to {r['out']}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
