"""Reading recordings: streaming, so a killed (truncated) file reads up to its last chunk.

:func:`iter_raw` gives the CDR bytes (parse the hot topics with
:mod:`aiauv_description.messages.wire`), :func:`iter_messages` objects decoded by mcap_ros2 from the
schemas in the file; :func:`read_topics` groups either by topic.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterable, Iterator, List, Optional, Tuple

from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from .schemas import RecordingError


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
    schemas: Dict[int, Schema] = field(default_factory=dict)
    channels: Dict[int, Channel] = field(default_factory=dict)
    metadata: List[Metadata] = field(default_factory=list)
    attachments: List[Attachment] = field(default_factory=list)
    truncated: bool = False  # the file ended inside a record or without its footer
    error: str = ''          # what ended the pass early ('' if the footer was reached)


def iter_records(path: os.PathLike | str, contents: Optional[StreamContents] = None
                 ) -> Iterator[Message]:
    """Stream the messages of a file in file order, tolerating truncation.

    Schemas, channels, metadata and attachments met on the way go into ``contents`` (if
    given). A file cut inside a chunk yields everything up to the last complete chunk; the
    cut is reported in ``contents.truncated`` and ``contents.error``, not raised.
    """
    contents = contents if contents is not None else StreamContents()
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


def scan(path: os.PathLike | str) -> StreamContents:
    """One streaming pass over a file: what it holds besides the messages."""
    contents = StreamContents()
    for _ in iter_records(path, contents):
        pass
    return contents


def channel_records(path: os.PathLike | str, topics: Optional[Iterable[str]],
                    contents: StreamContents) -> Iterator[Tuple[Message, Channel]]:
    """``(message, its channel)`` in file order, of the ``topics`` (None: all)."""
    wanted = set(topics) if topics is not None else None
    for rec in iter_records(path, contents):
        ch = contents.channels.get(rec.channel_id)
        if ch is not None and (wanted is None or ch.topic in wanted):
            yield rec, ch


def read_metadata(path: os.PathLike | str) -> Dict[str, Dict[str, str]]:
    """All MCAP metadata records of a file, name → dict (streaming; works on cut files)."""
    return {m.name: dict(m.metadata) for m in scan(path).metadata}


def iter_messages(path: os.PathLike | str, topics: Optional[Iterable[str]] = None,
                  undecodable: Optional[List[str]] = None) -> Iterator[RecordedMessage]:
    """Decoded messages (mcap_ros2 decoder, from the schemas in the file) in file order.

    Streaming, so it also reads a truncated file up to its last complete chunk. Message
    objects are mcap_ros2's dynamic classes (attribute access like the ROS classes).
    ``undecodable``: a list that receives the topic of every message whose bytes do not decode
    as its type (a foreign process's garbage, recorded as received), which is then skipped;
    None: such a message raises.
    """
    contents = StreamContents()
    factory = DecoderFactory()
    decoders: Dict[int, Any] = {}
    for rec, ch in channel_records(path, topics, contents):
        dec = decoders.get(ch.id)
        if dec is None:
            dec = factory.decoder_for(ch.message_encoding, contents.schemas.get(ch.schema_id))
            if dec is None:
                raise RecordingError(f'no decoder for channel {ch.topic!r} '
                                     f'({ch.message_encoding})')
            decoders[ch.id] = dec
        schema = contents.schemas[ch.schema_id]
        try:
            msg = dec(rec.data)
        except Exception:  # noqa: BLE001 - bad bytes end in any of struct/Unicode/Index errors
            if undecodable is None:
                raise
            undecodable.append(ch.topic)
            continue
        yield RecordedMessage(ch.topic, schema.name, rec.log_time, rec.publish_time, msg)


def iter_raw(path: os.PathLike | str, topics: Optional[Iterable[str]] = None
             ) -> Iterator[RecordedMessage]:
    """Like :func:`iter_messages`, but ``msg`` is the message's CDR bytes, undecoded (fast:
    parse what is needed with :mod:`aiauv_description.messages.wire`)."""
    contents = StreamContents()
    for rec, ch in channel_records(path, topics, contents):
        schema = contents.schemas.get(ch.schema_id)
        yield RecordedMessage(ch.topic, schema.name if schema else '', rec.log_time,
                              rec.publish_time, rec.data)


def read_topics(path: os.PathLike | str, topics: Optional[Iterable[str]] = None,
                raw: bool = False) -> Dict[str, List[RecordedMessage]]:
    """Decoded messages per topic, each list in file order (log-time order for lockstep and
    one-process recordings; a real-time recording is written in read order, in batches, so
    sort by ``log_time_ns`` there), with log and publish times. Topics absent from the file
    are absent here. ``raw``: the messages' CDR bytes instead of decoded messages
    (:func:`iter_raw`)."""
    out: Dict[str, List[RecordedMessage]] = {}
    for m in (iter_raw if raw else iter_messages)(path, topics):
        out.setdefault(m.topic, []).append(m)
    return out



def recording_parts(path: os.PathLike | str) -> List[Path]:
    """A run's recording in order: ``path`` (``run.mcap``), then the numbered parts a
    restarted recorder wrote beside it (``run.1.mcap``, ``run.2.mcap``, ... while they exist).
    """
    first = Path(path)
    parts, n = [first], 1
    while True:
        nxt = first.with_name(f'{first.stem}.{n}{first.suffix}')
        if not nxt.exists():
            return parts
        parts.append(nxt)
        n += 1


def read_parts(path: os.PathLike | str, topics: Optional[Iterable[str]] = None,
               raw: bool = False) -> Dict[str, List[RecordedMessage]]:
    """:func:`read_topics` over every part of :func:`recording_parts`, each topic's messages
    concatenated in part order."""
    out: Dict[str, List[RecordedMessage]] = {}
    for part in recording_parts(path):
        for topic, msgs in read_topics(part, topics, raw).items():
            out.setdefault(topic, []).extend(msgs)
    return out
