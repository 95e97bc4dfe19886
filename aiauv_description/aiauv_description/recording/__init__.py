"""MCAP recordings written the way rosbag2's MCAP storage writes them (pure core, no rclpy).

One writer serves the recorder node (raw CDR bytes taken off the wire) and the one-process
simulation (ROS message objects serialized here, without rclpy), so both produce files that
``ros2 bag info``, Foxglove, ``rosbags`` and the ``mcap`` tools open unchanged
(INTERFACES.md, "Recordings"):

- profile ``ros2``; one schema per message type, named ``pkg/msg/Type``, encoding
  ``ros2msg``, data = the *full* concatenated definition (the type's ``.msg`` text, then
  every nested type once, depth first in sorted order, each after a line of 80 ``=`` and
  ``MSG: pkg/Type``) — the rule of rosbag2's ``LocalMessageDefinitionSource``;
- one channel per topic, message encoding ``cdr``, channel metadata
  ``offered_qos_profiles`` (rosbag2 v9 YAML: policy names as strings) and
  ``topic_type_hash`` (RIHS01, read from the type's ``.json`` in the share directory);
- publish time = the header stamp (the caller passes it), log time = the caller's choice
  (the tick in lockstep and in the one-process run; the wall-clock receive time in real time).

Crash safety: a chunk is closed and the file flushed to the OS at least every
``flush_period_s`` of wall time (default 0.5 s) or when it reaches ``chunk_size`` bytes, so a
SIGKILL loses about the last half second and a streaming reader reads the file up to its last
complete chunk. :func:`recover` rewrites such a file with a full summary and index.

The MCAP metadata records (``add_metadata``) carry the scenario, the resolved parameters, the
seed, the git commit and the package versions; :func:`collect_provenance` gathers the last two.
"""
from __future__ import annotations

import importlib
import json
import operator
import os
import re
import struct
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple

from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

#: The delimiter line of a concatenated ``ros2msg`` definition (rosbag2: exactly 80 '=').
DEFINITION_SEPARATOR = '=' * 80

#: The primitive field types of the .msg format (they have no definition of their own).
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})

#: rosbag2's "infinite" duration in its QoS YAML (rmw's RMW_DURATION_INFINITE split in s, ns).
_INFINITE_DURATION = {'sec': 9223372036, 'nsec': 854775807}

#: MCAP metadata record name under which rosbag2 stores its bag information YAML.
ROSBAG2_METADATA_NAME = 'rosbag2'

_TYPE_RE = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$')


class RecordingError(RuntimeError):
    """A recording cannot be written or read as asked (unknown type, topic, closed file)."""


# --------------------------------------------------------------------------------------------
# Message types and their definitions
# --------------------------------------------------------------------------------------------
def split_type(type_name: str) -> Tuple[str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` → ``(pkg, Type)``; anything else is an error."""
    m = _TYPE_RE.match(type_name.strip())
    if not m:
        raise RecordingError(f"message type {type_name!r}: expected 'pkg/msg/Type' or 'pkg/Type'")
    return m.group(1), m.group(3)


def normalize_type(type_name: str) -> str:
    """The schema name rosbag2 writes: ``pkg/msg/Type``."""
    pkg, name = split_type(type_name)
    return f'{pkg}/msg/{name}'


def type_name_of(msg: Any) -> str:
    """``pkg/msg/Type`` of a rosidl-generated Python message object or class."""
    cls = msg if isinstance(msg, type) else type(msg)
    module = cls.__module__.split('.')  # e.g. nav_msgs.msg._odometry
    if len(module) < 2 or module[1] != 'msg':
        raise RecordingError(f'{cls!r} is not a rosidl-generated message class')
    return f'{module[0]}/msg/{cls.__name__}'


def message_class(type_name: str) -> type:
    """Import the Python class of ``pkg/msg/Type`` (no rclpy needed)."""
    pkg, name = split_type(type_name)
    try:
        return getattr(importlib.import_module(f'{pkg}.msg'), name)
    except (ImportError, AttributeError) as exc:
        raise RecordingError(f'message type {type_name!r} is not importable: {exc}') from exc


def share_dirs() -> List[Path]:
    """Directories that may hold ``<pkg>/msg/<Type>.msg``: ``sys.prefix/share`` and the
    ``share`` dir of every ``AMENT_PREFIX_PATH`` entry (the pip-installed ROS wheels put them
    in the venv's share, a sourced ROS install in its prefixes)."""
    candidates = [Path(sys.prefix) / 'share']
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / 'share')
    seen: List[Path] = []
    for c in candidates:
        if c.is_dir() and c not in seen:
            seen.append(c)
    return seen


def _interface_file(type_name: str, suffix: str) -> Optional[Path]:
    pkg, name = split_type(type_name)
    for share in share_dirs():
        p = share / pkg / 'msg' / f'{name}{suffix}'
        if p.is_file():
            return p
    return None


def _msg_dependencies(text: str, package: str) -> List[str]:
    """Non-primitive field types of a .msg text, as written (``pkg/Type``), sorted.

    Unqualified names are in the message's own package (``Pose`` in geometry_msgs). This
    mirrors rosbag2's dependency scan, which keeps them in a sorted set.
    """
    deps = set()
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        if '=' in field_type or '<' in field_type:  # bounded string "string<=5" / malformed
            continue
        base = field_type.split('[', 1)[0]
        if base in PRIMITIVE_TYPES:
            continue
        deps.add(base if '/' in base else f'{package}/{base}')
    return sorted(deps)


def full_definition(type_name: str) -> str:
    """The full concatenated ``ros2msg`` definition of a type, as rosbag2 stores it.

    The type's own ``.msg`` text comes first, undelimited; then each nested type, once,
    depth first with dependencies in sorted order, each preceded by ``"\\n"``, a line of 80
    ``=`` and ``MSG: pkg/Type`` (the name as the referring field writes it).

    Raises
    ------
    RecordingError
        If a ``.msg`` file is not found in any :func:`share_dirs` entry.
    """
    seen: set = set()

    def text_of(name: str) -> Tuple[str, str]:
        path = _interface_file(name, '.msg')
        if path is None:
            raise RecordingError(
                f"no .msg definition for {name!r} under {[str(d) for d in share_dirs()]}")
        return path.read_text(), split_type(name)[0]

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecordingError(f'definition of {type_name!r} nests too deeply')
        text, pkg = text_of(name)
        out = text
        for dep in _msg_dependencies(text, pkg):
            if dep in seen:
                continue
            seen.add(dep)
            out += '\n' + DEFINITION_SEPARATOR + '\n' + f'MSG: {dep}\n' + append(dep, depth - 1)
        return out

    return append(normalize_type(type_name), 50)


def type_hash(type_name: str) -> Optional[str]:
    """RIHS01 type hash of a type from its ``.json`` type description (None if absent)."""
    path = _interface_file(type_name, '.json')
    if path is None:
        return None
    try:
        hashes = json.loads(path.read_text()).get('type_hashes', [])
    except (OSError, ValueError):
        return None
    want = normalize_type(type_name)
    for h in hashes:
        if h.get('type_name') == want:
            return h.get('hash_string')
    return None


def qos_profiles_yaml(mode: str = 'lockstep', depth: Optional[int] = None) -> str:
    """``offered_qos_profiles`` channel metadata the way rosbag2 (v9, Jazzy) writes it.

    Parameters
    ----------
    mode : {'lockstep', 'realtime'}
        The contract's QoS (INTERFACES.md, "QoS"): reliable, volatile; keep-all in lockstep,
        keep-last 50 in real time.
    depth : int, optional
        Keep-last depth (real time); default 50. rosbag2 writes depth 0 for keep-all.
    """
    if mode == 'lockstep':
        history, d = 'keep_all', 0
    elif mode == 'realtime':
        history, d = 'keep_last', 50 if depth is None else int(depth)
    else:
        raise RecordingError(f"qos mode: expected 'lockstep' or 'realtime', got {mode!r}")
    inf = f"\n    sec: {_INFINITE_DURATION['sec']}\n    nsec: {_INFINITE_DURATION['nsec']}"
    return (f'- history: {history}\n  depth: {d}\n  reliability: reliable\n'
            f'  durability: volatile\n  deadline:{inf}\n  lifespan:{inf}\n'
            f'  liveliness: automatic\n  liveliness_lease_duration:{inf}\n'
            f'  avoid_ros_namespace_conventions: false')


# --------------------------------------------------------------------------------------------
# CDR serialization without rclpy
# --------------------------------------------------------------------------------------------
# Struct codes and sizes (= CDR alignment) of rosidl basic types.
_BASIC = {
    'boolean': ('?', 1), 'octet': ('B', 1), 'char': ('B', 1), 'uint8': ('B', 1),
    'int8': ('b', 1), 'int16': ('h', 2), 'uint16': ('H', 2), 'short': ('h', 2),
    'unsigned short': ('H', 2), 'int32': ('i', 4), 'uint32': ('I', 4), 'long': ('i', 4),
    'unsigned long': ('I', 4), 'int64': ('q', 8), 'uint64': ('Q', 8), 'long long': ('q', 8),
    'unsigned long long': ('Q', 8), 'float': ('f', 4), 'double': ('d', 8)}
_ZEROS = [bytes(k) for k in range(9)]
_U32 = struct.Struct('<I')


class _Out:
    """Output buffer of one serialization; ``pads`` collects alignment byte offsets."""
    __slots__ = ('buf', 'pads')

    def __init__(self, pads: Optional[list] = None):
        self.buf = bytearray(b'\x00\x01\x00\x00')  # encapsulation: CDR little endian
        self.pads = pads


def _align(out: _Out, n: int) -> None:
    # CDR alignment is relative to the end of the 4-byte encapsulation header.
    r = (len(out.buf) - 4) % n
    if r:
        k = n - r
        if out.pads is not None:
            out.pads.extend(range(len(out.buf), len(out.buf) + k))
        out.buf += _ZEROS[k]


def _scalar_bytes(v: Any) -> int:
    # rosidl gives byte fields as bytes of length 1 and char fields as str or int.
    if isinstance(v, (bytes, bytearray)):
        return v[0]
    if isinstance(v, str):
        return ord(v)
    return int(v)


def _flat_fields(cls: type, prefix: str = '') -> Optional[List[Tuple[str, str, int]]]:
    """(dotted attribute, struct code, count) of a message made only of fixed-size
    numeric fields of one size (Vector3, Pose, Time ...), which CDR lays out with no
    inner padding; None for anything else."""
    from rosidl_parser import definition as d
    out: List[Tuple[str, str, int]] = []
    names = list(cls.get_fields_and_field_types())
    if not names:
        return None
    for name, t in zip(names, cls.SLOT_TYPES):
        if isinstance(t, d.BasicType) and t.typename in _BASIC and t.typename not in (
                'boolean', 'octet', 'char'):
            out.append((prefix + name, _BASIC[t.typename][0], 1))
        elif isinstance(t, d.NamespacedType):
            sub = _flat_fields(_nested_class(t), prefix + name + '.')
            if sub is None:
                return None
            out.extend(sub)
        else:
            return None
    if len({struct.calcsize(c) for _, c, _ in out}) != 1:
        return None
    return out


def _nested_class(t: Any) -> type:
    return getattr(importlib.import_module('.'.join(t.namespaces)), t.name)


def _field_writer(t: Any):
    """A function ``(out, value)`` that writes one field of rosidl type ``t`` in CDR."""
    from rosidl_parser import definition as d
    if isinstance(t, d.BasicType):
        code, size = _BASIC[t.typename]
        st = struct.Struct('<' + code)
        if t.typename in ('octet', 'char'):
            def w(out, v):
                out.buf += st.pack(_scalar_bytes(v))
        elif size == 1:
            def w(out, v):
                out.buf += st.pack(v)
        else:
            def w(out, v):
                _align(out, size)
                out.buf += st.pack(v)
        return w
    if isinstance(t, d.AbstractWString):
        raise RecordingError('CDR: wstring fields are not supported by this encoder')
    if isinstance(t, d.AbstractString):
        def w(out, v):
            data = v.encode('utf-8')
            _align(out, 4)
            out.buf += _U32.pack(len(data) + 1)
            out.buf += data
            out.buf += b'\x00'
        return w
    if isinstance(t, d.NamespacedType):
        return _message_writer(_nested_class(t))
    if isinstance(t, d.AbstractNestedType):  # Array (fixed), bounded/unbounded sequences
        fixed = isinstance(t, d.Array)
        vt = t.value_type
        if isinstance(vt, d.BasicType):
            code, size = _BASIC[vt.typename]

            def w(out, v):
                n = len(v)
                if not fixed:
                    _align(out, 4)
                    out.buf += _U32.pack(n)
                if n:  # Fast CDR aligns to the element size only when there are elements
                    _align(out, size)
                    if isinstance(v, (bytes, bytearray)):
                        out.buf += v
                    elif isinstance(v, list) and vt.typename in ('octet', 'char'):
                        out.buf += bytes(_scalar_bytes(x) for x in v)
                    else:
                        out.buf += struct.pack(f'<{n}{code}', *v) if isinstance(v, (list, tuple)) \
                            else _np_bytes(v, code)
            return w
        elem = _field_writer(vt)

        def w(out, v):
            if not fixed:
                _align(out, 4)
                out.buf += _U32.pack(len(v))
            for x in v:
                elem(out, x)
        return w
    raise RecordingError(f'CDR: unsupported field type {t!r}')


def _np_bytes(v: Any, code: str) -> bytes:
    """array.array / numpy array → little-endian bytes of struct type ``code``."""
    import numpy as np
    return np.asarray(v, dtype=np.dtype(code).newbyteorder('<')).tobytes()


_MESSAGE_WRITERS: Dict[type, Any] = {}


def _message_writer(cls: type):
    """A function ``(out, msg)`` that writes a message of class ``cls`` (cached)."""
    w = _MESSAGE_WRITERS.get(cls)
    if w is not None:
        return w
    flat = _flat_fields(cls)
    if flat is not None:
        # All leaves the same size: one alignment, one struct, no inner padding.
        size = struct.calcsize(flat[0][1])
        st = struct.Struct('<' + ''.join(c for _, c, _ in flat))
        get = operator.attrgetter(*[a for a, _, _ in flat])
        if len(flat) == 1:
            def w(out, msg):
                _align(out, size)
                out.buf += st.pack(get(msg))
        else:
            def w(out, msg):
                _align(out, size)
                out.buf += st.pack(*get(msg))
    else:
        names = list(cls.get_fields_and_field_types())
        if not names:
            def w(out, msg):  # empty structure: rosidl adds one uint8 member
                out.buf += b'\x00'
        else:
            writers = [(operator.attrgetter(n), _field_writer(t))
                       for n, t in zip(names, cls.SLOT_TYPES)]

            def w(out, msg):
                for get, fw in writers:
                    fw(out, get(msg))
    _MESSAGE_WRITERS[cls] = w
    return w


class CdrEncoder:
    """Serialize message objects of one type to CDR (XCDR1, little endian) the way
    rmw_fastrtps does, without rclpy.

    Built from the rosidl-generated class's introspection (``SLOT_TYPES``), so it follows
    the exact field types. Follows Fast CDR where CDR leaves room: an empty primitive
    sequence adds no alignment. Padding bytes are zero. rclpy's ``serialize_message``
    (rmw_fastrtps) leaves its padding bytes uninitialised and sizes its buffer by the
    type's size *estimate*, so its bytes differ from these in padding bytes and in a
    tail of slack bytes after the message, and nowhere else (tested).
    """

    def __init__(self, type_name: str):
        self.type_name = normalize_type(type_name)
        self.cls = message_class(self.type_name)
        self._write = _message_writer(self.cls)

    def __call__(self, msg: Any) -> bytes:
        out = _Out()
        self._write(out, msg)
        return bytes(out.buf)

    def encode_with_padding(self, msg: Any) -> Tuple[bytes, List[int]]:
        """The bytes and the offsets of every alignment (padding) byte in them."""
        out = _Out(pads=[])
        self._write(out, msg)
        return bytes(out.buf), list(out.pads)


def serialize(msg: Any) -> bytes:
    """CDR bytes of a message object, without rclpy (cached encoder per type)."""
    name = type_name_of(msg)
    enc = _ENCODERS.get(name)
    if enc is None:
        enc = _ENCODERS[name] = CdrEncoder(name)
    return enc(msg)


_ENCODERS: Dict[str, CdrEncoder] = {}


# --------------------------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------------------------
#: Distributions whose versions a recording names (those that shape the numbers in it).
PROVENANCE_PACKAGES = ('numpy', 'scipy', 'pin', 'casadi', 'daqp', 'filterpy', 'mcap',
                       'mcap-ros2-support', 'ros-jazzy-rclpy', 'PyYAML', 'matplotlib')


def collect_provenance(root: Optional[os.PathLike] = None,
                       packages: Sequence[str] = PROVENANCE_PACKAGES) -> Dict[str, str]:
    """Git commit of the project and versions of the packages, as an MCAP metadata dict.

    Only read-only git commands are run. Keys: ``git_commit`` (``unknown`` outside a
    repository or before the first commit), ``git_dirty`` (``true``/``false``/``unknown``),
    ``python``, ``platform`` and ``version.<distribution>`` (``absent`` if not installed).
    """
    from importlib import metadata as md
    root = Path(root) if root is not None else Path(__file__).resolve().parents[2]
    out: Dict[str, str] = {}

    def git(*args: str) -> Optional[str]:
        try:
            r = subprocess.run(['git', '-C', str(root), *args], capture_output=True, text=True,
                               timeout=10)
        except (OSError, subprocess.SubprocessError):
            return None
        return r.stdout.strip() if r.returncode == 0 else None

    out['git_commit'] = git('rev-parse', 'HEAD') or 'unknown'
    status = git('status', '--porcelain', '--untracked-files=no')
    out['git_dirty'] = 'unknown' if status is None else ('true' if status else 'false')
    out['python'] = sys.version.split()[0]
    out['platform'] = sys.platform
    for name in packages:
        try:
            out[f'version.{name}'] = md.version(name)
        except md.PackageNotFoundError:
            out[f'version.{name}'] = 'absent'
    return out


def _as_str_dict(name: str, data: Mapping[str, Any]) -> Dict[str, str]:
    """MCAP metadata values are strings: keep str, JSON-encode anything else."""
    if not isinstance(data, Mapping):
        raise RecordingError(f'metadata {name!r}: expected a mapping, got {type(data).__name__}')
    return {str(k): v if isinstance(v, str) else json.dumps(v, sort_keys=True, default=str)
            for k, v in data.items()}


# --------------------------------------------------------------------------------------------
# Writer
# --------------------------------------------------------------------------------------------
class McapRecorder:
    """Write a rosbag2-compatible MCAP file (see the module docstring).

    Parameters
    ----------
    path : path-like
        Output file (created or truncated; its directory is created).
    metadata : dict of str to dict of str to str, optional
        MCAP metadata records written at the start of the file (so a killed recording keeps
        them): e.g. ``{'scenario': {...}, 'parameters': {...}, 'seed': {'seed': '1'},
        'provenance': collect_provenance()}``. Non-string values are JSON-encoded.
    chunk_size : int
        Chunk size [bytes] at which a chunk is closed (256 KiB: well under a second of a
        lockstep run, small enough that a kill loses little).
    flush_period_s : float
        Wall time [s] after which a chunk with messages in it is closed and the file
        flushed to the OS on the next write or :meth:`flush` (crash safety; 0.5 s so a
        SIGKILL loses about 1 s at most).
    compression : {'zstd', 'lz4', 'none'}
        Chunk compression (rosbag2's MCAP storage default is zstd).
    qos_mode : {'lockstep', 'realtime'}
        Which contract QoS to write in each channel's ``offered_qos_profiles``.
    """

    def __init__(self, path: os.PathLike | str,
                 metadata: Optional[Mapping[str, Mapping[str, Any]]] = None,
                 chunk_size: int = 256 * 1024, flush_period_s: float = 0.5,
                 compression: str = 'zstd', qos_mode: str = 'lockstep'):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            comp = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                    'none': CompressionType.NONE}[compression]
        except KeyError:
            raise RecordingError(f"compression: expected zstd, lz4 or none, got {compression!r}")
        self._qos_yaml = qos_profiles_yaml(qos_mode)
        self._file = open(self.path, 'wb')
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=comp)
        # The mcap Writer closes chunks by size only; closing one on time needs its private
        # method. Fall back to size-only chunks (and say so) if a future mcap renames it.
        self._finalize_chunk = getattr(self._writer, '_Writer__finalize_chunk', None)
        self._writer.start(profile='ros2', library='aiauv_description.recording (mcap)')
        self._schemas: Dict[str, int] = {}
        self._channels: Dict[str, int] = {}
        self._topic_types: Dict[str, str] = {}
        self._encoders: Dict[str, CdrEncoder] = {}
        self.counts: Dict[str, int] = {}
        self._flush_period = float(flush_period_s)
        self._last_flush = time.monotonic()
        self._pending = False
        self._t_first: Optional[int] = None
        self._t_last: Optional[int] = None
        self._closed = False
        for name, data in (metadata or {}).items():
            self.add_metadata(name, data)
        self._file.flush()

    # -- set-up ------------------------------------------------------------------------------
    def add_metadata(self, name: str, data: Mapping[str, Any]) -> None:
        """Write one MCAP metadata record (name → string map)."""
        self._check_open()
        self._writer.add_metadata(name, _as_str_dict(name, data))

    def add_topic(self, topic: str, type_name: str, qos_yaml: Optional[str] = None) -> int:
        """Register a topic (a channel) and, once per type, its schema; returns the channel id.

        Re-adding a topic with the same type is a no-op; with another type it is an error
        (one channel per topic).
        """
        self._check_open()
        type_name = normalize_type(type_name)
        if topic in self._channels:
            if self._topic_types[topic] != type_name:
                raise RecordingError(f'topic {topic!r} already recorded as '
                                     f'{self._topic_types[topic]}, not {type_name}')
            return self._channels[topic]
        if type_name not in self._schemas:
            definition = full_definition(type_name)
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding='ros2msg', data=definition.encode())
            self._encoders[type_name] = CdrEncoder(type_name)
        meta = {'offered_qos_profiles': qos_yaml if qos_yaml is not None else self._qos_yaml}
        h = type_hash(type_name)
        if h:
            meta['topic_type_hash'] = h
        cid = self._writer.register_channel(topic=topic, message_encoding='cdr',
                                            schema_id=self._schemas[type_name], metadata=meta)
        self._channels[topic] = cid
        self._topic_types[topic] = type_name
        self.counts[topic] = 0
        return cid

    @property
    def topics(self) -> Dict[str, str]:
        """Topic → ``pkg/msg/Type`` of every registered channel."""
        return dict(self._topic_types)

    # -- writing -----------------------------------------------------------------------------
    def write_raw(self, topic: str, cdr_bytes: bytes, log_time_ns: int,
                  publish_time_ns: Optional[int] = None) -> None:
        """Write serialized CDR bytes unchanged (the recorder's path: no round trip).

        ``publish_time_ns`` is the header stamp [ns] (``log_time_ns`` if not given).
        """
        self._check_open()
        cid = self._channels.get(topic)
        if cid is None:
            raise RecordingError(f'topic {topic!r} was not added (add_topic first)')
        log_time_ns = int(log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        if log_time_ns < 0 or publish_time_ns < 0:
            raise RecordingError(f'topic {topic!r}: negative time {log_time_ns} / '
                                 f'{publish_time_ns} ns')
        self.counts[topic] += 1
        self._writer.add_message(channel_id=cid, log_time=log_time_ns, data=bytes(cdr_bytes),
                                 publish_time=publish_time_ns, sequence=self.counts[topic])
        self._pending = True
        self._t_first = log_time_ns if self._t_first is None else min(self._t_first, log_time_ns)
        self._t_last = log_time_ns if self._t_last is None else max(self._t_last, log_time_ns)
        self.flush()

    def write_msg(self, topic: str, msg: Any, log_time_ns: int,
                  publish_time_ns: Optional[int] = None) -> None:
        """Serialize a message object to CDR (no rclpy) and write it.

        The topic is added on first use with the message's type. ``publish_time_ns``
        defaults to the message's ``header.stamp`` (``log_time_ns`` for ``/clock`` and
        header-less types).
        """
        type_name = type_name_of(msg)
        if topic not in self._channels:
            self.add_topic(topic, type_name)
        elif self._topic_types[topic] != type_name:
            raise RecordingError(f'topic {topic!r} is {self._topic_types[topic]}, '
                                 f'got a {type_name}')
        if publish_time_ns is None:
            publish_time_ns = header_stamp_ns(msg)
            if publish_time_ns is None:
                publish_time_ns = log_time_ns
        self.write_raw(topic, self._encoders[type_name](msg), log_time_ns, publish_time_ns)

    def flush(self, force: bool = False) -> bool:
        """Close the open chunk and flush to the OS if ``flush_period_s`` has passed (or
        ``force``). Returns True if it flushed. Call it from a timer when messages pause."""
        if self._closed or not self._pending:
            return False
        now = time.monotonic()
        if not force and now - self._last_flush < self._flush_period:
            return False
        if self._finalize_chunk is not None:
            self._finalize_chunk()
        self._file.flush()
        self._last_flush = now
        self._pending = False
        return True

    # -- closing -----------------------------------------------------------------------------
    def close(self) -> None:
        """Write the summary (schemas, channels, statistics, chunk and metadata indexes),
        the footer, and close the file. Idempotent."""
        if self._closed:
            return
        self._writer.add_metadata(ROSBAG2_METADATA_NAME,
                                  {'serialized_metadata': self._bag_info_yaml()})
        self._writer.finish()
        self._file.flush()
        try:
            os.fsync(self._file.fileno())
        except OSError:
            pass
        self._file.close()
        self._closed = True

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> 'McapRecorder':
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise RecordingError(f'recording {self.path} is closed')

    def _bag_info_yaml(self) -> str:
        """rosbag2's bag information (version 9) for the ``rosbag2`` metadata record."""
        import yaml
        t0 = self._t_first or 0
        t1 = self._t_last or 0
        topics = []
        for topic, type_name in self._topic_types.items():
            topics.append({'topic_metadata': {
                'name': topic, 'type': type_name, 'serialization_format': 'cdr',
                'offered_qos_profiles': yaml.safe_load(self._qos_yaml),
                'type_description_hash': type_hash(type_name) or ''},
                'message_count': self.counts[topic]})
        info = {
            'version': 9, 'storage_identifier': 'mcap',
            'duration': {'nanoseconds': t1 - t0},
            'starting_time': {'nanoseconds_since_epoch': t0},
            'message_count': sum(self.counts.values()),
            'topics_with_message_count': topics,
            'compression_format': '', 'compression_mode': '',
            'relative_file_paths': [self.path.name],
            'files': [{'path': self.path.name,
                       'starting_time': {'nanoseconds_since_epoch': t0},
                       'duration': {'nanoseconds': t1 - t0},
                       'message_count': sum(self.counts.values())}],
            'custom_data': {}, 'ros_distro': 'jazzy'}
        return yaml.safe_dump(info, sort_keys=False)


def header_stamp_ns(msg: Any) -> Optional[int]:
    """``header.stamp`` of a message in ns, or None if it has no header."""
    header = getattr(msg, 'header', None)
    stamp = getattr(header, 'stamp', None)
    if stamp is None:
        return None
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def time_ns(t: float) -> int:
    """Seconds → integer ns, rounded (the tick's time as log time)."""
    return int(round(float(t) * 1e9))


# --------------------------------------------------------------------------------------------
# Lockstep log times
# --------------------------------------------------------------------------------------------
class TickAligner:
    """Log time of each message in a lockstep run: the tick it belongs to.

    The contract's rule (INTERFACES.md, "Lockstep"): the n-th message on a per-tick topic
    belongs to tick n, whatever its stamp, and the tick's time is that of the n-th
    ``/clock``. Messages that arrive before their tick's ``/clock`` (the recorder's
    subscriptions are served in no guaranteed order) wait here until it comes. This is
    stronger than "the latest /clock received", which a lagging recorder would get wrong
    when it takes ``/clock`` of tick k+1 before a tick-k message of another topic.

    Re-synchronisation: a per-tick message's stamp never exceeds its tick (tick-computed
    data is stamped with the tick, measurements with an earlier time). A stamp later than
    the tick given by the count means the recorder missed messages of that topic (it
    started late); the topic's count is then moved to the tick whose time equals the stamp
    and the jump is counted in ``resyncs``.

    Topics in ``free_topics`` (``/diagnostics``, ``/aiauv/setpoint``: not one per tick) get
    the latest ``/clock`` received (or their stamp before the first one).

    Parameters
    ----------
    free_topics : iterable of str
        Topics that are not published once per tick.
    max_pending : int
        A per-tick topic more than this many messages ahead of ``/clock`` is treated as
        free (and counted in ``overflows``), so memory stays bounded.
    """

    def __init__(self, free_topics: Iterable[str] = (), max_pending: int = 10000):
        self.free = set(free_topics)
        self.clock_ns: List[int] = []          # time of tick i [ns], in arrival order
        self._index: Dict[str, int] = {}       # ticks each per-tick topic has consumed
        self._pending: Dict[str, List[Tuple[bytes, int]]] = {}
        self.max_pending = int(max_pending)
        self.resyncs = 0
        self.overflows = 0

    @property
    def latest_ns(self) -> Optional[int]:
        return self.clock_ns[-1] if self.clock_ns else None

    def on_clock(self, t_ns: int) -> List[Tuple[str, bytes, int, int]]:
        """Register the next tick; returns the waiting messages it releases as
        ``(topic, data, log_time_ns, publish_time_ns)``."""
        self.clock_ns.append(int(t_ns))
        out: List[Tuple[str, bytes, int, int]] = []
        for topic, queue in self._pending.items():
            while queue:
                data, stamp = queue[0]
                log = self._assign(topic, stamp)
                if log is None:
                    break
                queue.pop(0)
                out.append((topic, data, log, stamp))
        return out

    def on_message(self, topic: str, data: bytes, stamp_ns: Optional[int]
                   ) -> List[Tuple[str, bytes, int, int]]:
        """A message arrived; returns what can be written now (it, or nothing yet)."""
        latest = self.latest_ns
        if topic in self.free:
            log = latest if latest is not None else (stamp_ns or 0)
            return [(topic, data, log, stamp_ns if stamp_ns is not None else log)]
        stamp = stamp_ns if stamp_ns is not None else (latest or 0)
        queue = self._pending.setdefault(topic, [])
        if not queue:
            log = self._assign(topic, stamp)
            if log is not None:
                return [(topic, data, log, stamp)]
        if len(queue) >= self.max_pending:
            self.overflows += 1
            return [(topic, data, latest if latest is not None else stamp, stamp)]
        queue.append((data, stamp))
        return []

    def drain(self) -> List[Tuple[str, bytes, int, int]]:
        """At shutdown: everything still waiting, with the latest tick as log time."""
        latest = self.latest_ns
        out = [(topic, data, latest if latest is not None else stamp, stamp)
               for topic, queue in self._pending.items() for data, stamp in queue]
        self._pending.clear()
        return out

    def _assign(self, topic: str, stamp: int) -> Optional[int]:
        n = self._index.get(topic, 0)
        if n >= len(self.clock_ns):
            return None
        if stamp > self.clock_ns[n]:
            # Missed messages of this topic: jump to the tick stamped like the message.
            import bisect
            k = bisect.bisect_left(self.clock_ns, stamp, lo=n)
            if k < len(self.clock_ns) and self.clock_ns[k] == stamp:
                self.resyncs += 1
                n = k
            elif k >= len(self.clock_ns):
                return None  # its /clock has not come yet
        self._index[topic] = n + 1
        return self.clock_ns[n]


# --------------------------------------------------------------------------------------------
# Reading and recovery
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RecordedMessage:
    """One message of a recording: topic, type, times [ns] and the decoded object."""
    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    msg: Any

    @property
    def log_time(self) -> float:
        """Log time [s]."""
        return self.log_time_ns * 1e-9


@dataclass
class StreamContents:
    """What a streaming pass over a (possibly truncated) file found."""
    schemas: Dict[int, Schema]
    channels: Dict[int, Channel]
    metadata: List[Metadata]
    attachments: List[Attachment]
    truncated: bool          # the file ended inside a record or without its footer
    error: str               # what ended the pass early ('' if the footer was reached)


def iter_records(path: os.PathLike | str, contents: Optional[StreamContents] = None
                 ) -> Iterator[Message]:
    """Stream the messages of a file in file order, tolerating truncation.

    Schemas, channels, metadata and attachments met on the way go into ``contents`` (if
    given). A file cut inside a chunk yields everything up to the last complete chunk; the
    cut is reported in ``contents.truncated`` and ``contents.error``, not raised.
    """
    contents = contents if contents is not None else StreamContents({}, {}, [], [], False, '')
    footer = False
    with open(path, 'rb') as f:
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Message):
                    yield rec
                elif isinstance(rec, Schema):
                    contents.schemas.setdefault(rec.id, rec)
                elif isinstance(rec, Channel):
                    contents.channels.setdefault(rec.id, rec)
                elif isinstance(rec, Metadata):
                    contents.metadata.append(rec)
                elif isinstance(rec, Attachment):
                    contents.attachments.append(rec)
                elif isinstance(rec, Footer):
                    footer = True
        except Exception as exc:  # noqa: BLE001
            # a cut file ends in one of several errors (mcap's EndOfFile, struct.error,
            # zstd errors); all mean "no more complete records", none loses what was read
            contents.truncated = True
            contents.error = f'{type(exc).__name__}: {exc}'
            return
    if not footer:
        contents.truncated = True
        contents.error = contents.error or 'no footer'


def read_metadata(path: os.PathLike | str) -> Dict[str, Dict[str, str]]:
    """All MCAP metadata records of a file, name → dict (streaming; works on cut files)."""
    contents = StreamContents({}, {}, [], [], False, '')
    for _ in iter_records(path, contents):
        pass
    return {m.name: dict(m.metadata) for m in contents.metadata}


def iter_messages(path: os.PathLike | str, topics: Optional[Iterable[str]] = None
                  ) -> Iterator[RecordedMessage]:
    """Decoded messages (mcap_ros2 decoder, from the schemas in the file) in file order.

    Streaming, so it also reads a truncated file up to its last complete chunk. Message
    objects are mcap_ros2's dynamic classes (attribute access like the ROS classes).
    """
    from mcap_ros2.decoder import DecoderFactory
    wanted = set(topics) if topics is not None else None
    contents = StreamContents({}, {}, [], [], False, '')
    factory = DecoderFactory()
    decoders: Dict[int, Any] = {}
    for rec in iter_records(path, contents):
        ch = contents.channels.get(rec.channel_id)
        if ch is None or (wanted is not None and ch.topic not in wanted):
            continue
        dec = decoders.get(ch.id)
        if dec is None:
            schema = contents.schemas.get(ch.schema_id)
            dec = factory.decoder_for(ch.message_encoding, schema)
            if dec is None:
                raise RecordingError(f'no decoder for channel {ch.topic!r} '
                                     f'({ch.message_encoding})')
            decoders[ch.id] = dec
        schema = contents.schemas[ch.schema_id]
        yield RecordedMessage(ch.topic, schema.name, rec.log_time, rec.publish_time,
                              dec(rec.data))


def iter_raw(path: os.PathLike | str, topics: Optional[Iterable[str]] = None
             ) -> Iterator[RecordedMessage]:
    """Like :func:`iter_messages`, but ``msg`` is the message's CDR bytes, undecoded (fast:
    parse what is needed with :mod:`aiauv_description.ros.wire`)."""
    wanted = set(topics) if topics is not None else None
    contents = StreamContents({}, {}, [], [], False, '')
    for rec in iter_records(path, contents):
        ch = contents.channels.get(rec.channel_id)
        if ch is None or (wanted is not None and ch.topic not in wanted):
            continue
        schema = contents.schemas.get(ch.schema_id)
        yield RecordedMessage(ch.topic, schema.name if schema else '', rec.log_time,
                              rec.publish_time, rec.data)


def read_topics(path: os.PathLike | str, topics: Optional[Iterable[str]] = None,
                raw: bool = False) -> Dict[str, List[RecordedMessage]]:
    """Decoded messages per topic, each list in file order (log-time order for lockstep and
    one-process recordings; a real-time recording is written in read order, in batches, so
    sort by ``log_time_ns`` there), with log and publish times. Topics absent from the file are absent here.
    ``raw``: the messages' CDR bytes instead of decoded messages (:func:`iter_raw`)."""
    out: Dict[str, List[RecordedMessage]] = {}
    for m in (iter_raw if raw else iter_messages)(path, topics):
        out.setdefault(m.topic, []).append(m)
    return out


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
    comp = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
            'none': CompressionType.NONE}[compression]
    contents = StreamContents({}, {}, [], [], False, '')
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
            for m in contents.metadata[written_meta:]:
                if m.name != ROSBAG2_METADATA_NAME:
                    w.add_metadata(m.name, dict(m.metadata))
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
        for m in contents.metadata[written_meta:]:
            if m.name != ROSBAG2_METADATA_NAME:
                w.add_metadata(m.name, dict(m.metadata))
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
    import argparse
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
