"""MCAP recordings written the way rosbag2's MCAP storage writes them (pure core, no rclpy).

One concern a module: :mod:`.schemas` (type names, ``.msg`` definitions, type hashes, QoS
metadata, CDR of message objects), :mod:`.writer` (:class:`McapRecorder`, provenance, the
lockstep log-time rule :class:`TickAligner`), :mod:`.reader` (streaming readers) and
:mod:`.recovery` (:func:`recover` and its command line). The public names of all four are
re-exported here: ``from aiauv_description import recording as rec; rec.iter_raw(path)``.
The nodes are :mod:`.recorder_node` and :mod:`.replay_node` (they import rclpy).
"""
from .reader import (
    RecordedMessage,
    StreamContents,
    channel_records,
    iter_messages,
    iter_raw,
    iter_records,
    read_metadata,
    read_parts,
    read_topics,
    recording_parts,
    scan,
)
from .recovery import main, recover
from .schemas import (
    DEFINITION_SEPARATOR,
    PRIMITIVE_TYPES,
    RecordingError,
    encoder,
    full_definition,
    message_class,
    normalize_type,
    qos_profiles_yaml,
    serialize,
    share_dirs,
    split_type,
    type_hash,
    type_name_of,
)
from .writer import (
    PROVENANCE_PACKAGES,
    ROSBAG2_METADATA_NAME,
    McapRecorder,
    TickAligner,
    collect_provenance,
    header_stamp_ns,
)

__all__ = [
    'DEFINITION_SEPARATOR', 'McapRecorder', 'PRIMITIVE_TYPES', 'PROVENANCE_PACKAGES',
    'ROSBAG2_METADATA_NAME', 'RecordedMessage', 'RecordingError', 'StreamContents', 'TickAligner',
    'channel_records', 'collect_provenance', 'encoder', 'full_definition', 'header_stamp_ns',
    'iter_messages', 'iter_raw', 'iter_records', 'main', 'message_class', 'normalize_type',
    'qos_profiles_yaml', 'read_metadata', 'read_parts', 'read_topics', 'recording_parts',
    'recover', 'scan', 'serialize', 'share_dirs', 'split_type', 'type_hash', 'type_name_of']
