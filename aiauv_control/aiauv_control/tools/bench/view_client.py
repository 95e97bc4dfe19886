"""A minimal Foxglove WebSocket client (the ``websockets`` package), for the live view's tests and
its benchmark: connect, take the advertised channels, subscribe to all, collect the binary
message-data frames (or, ``read=False``, subscribe and then never read again: a stalled viewer).

The protocol (Foxglove's ws-protocol, subprotocol ``foxglove.sdk.v1`` as foxglove-sdk 0.30 speaks
it): JSON text frames (``serverInfo``, ``advertise``, ``unadvertise``, ...; the client sends
``subscribe``), and binary frames whose first byte is the opcode; opcode 1 is message data:
``uint32`` subscription id, ``uint64`` log time [ns], then the message bytes (little endian).
"""
from __future__ import annotations

import asyncio
import json
import struct
import threading
import time
from typing import Dict, Iterable, List, Optional, Tuple

SUBPROTOCOL = 'foxglove.sdk.v1'
OP_MESSAGE_DATA = 1
_DATA_HEADER = struct.Struct('<BIQ')


def parse_message_data(frame: bytes) -> Tuple[int, int, bytes]:
    """``(subscription id, log time [ns], payload)`` of a binary message-data frame."""
    if len(frame) < _DATA_HEADER.size or frame[0] != OP_MESSAGE_DATA:
        raise ValueError(f'not a message-data frame (opcode {frame[:1]!r})')
    _, sub_id, log_time = _DATA_HEADER.unpack_from(frame)
    return sub_id, log_time, frame[_DATA_HEADER.size:]


class ViewClient:
    """A client in a thread of its own (see the module docstring).

    Attributes
    ----------
    channels : dict
        Channel id → the advertised channel (``topic``, ``encoding``, ``schemaName``,
        ``schemaEncoding``, ``schema``).
    messages : dict
        Topic → list of ``(log time [ns], payload bytes)`` received (``read=True``).
    """

    def __init__(self, url: str, read: bool = True, min_channels: int = 1,
                 connect_timeout: float = 60.0, topics: Optional[Iterable[str]] = None):
        self.url, self.read, self.min_channels = url, read, min_channels
        self.topics = None if topics is None else set(topics)   # None: every channel
        self.connect_timeout = connect_timeout
        self.channels: Dict[int, dict] = {}
        self.messages: Dict[str, List[Tuple[int, bytes]]] = {}
        self.subscribed: Dict[int, int] = {}   # subscription id -> channel id
        self.error: Optional[BaseException] = None
        self.closed_by_server = False
        self.unadvertised: set = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> 'ViewClient':
        self._thread.start()
        return self

    def stop(self, timeout: float = 10.0) -> None:
        self._stop.set()
        self._thread.join(timeout)

    def _run(self) -> None:
        # lazy: websockets only when a client connects
        from websockets.exceptions import ConnectionClosedOK
        try:
            asyncio.run(self._main())
        except ConnectionClosedOK:   # the server stopped (the run ended): a normal end
            self.closed_by_server = True
        except BaseException as exc:  # noqa: BLE001  (reported to the caller)
            self.error = exc

    async def _connect(self):
        import websockets  # lazy: websockets only when a client connects
        t0 = time.monotonic()
        while True:
            try:
                return await websockets.connect(self.url, subprotocols=[SUBPROTOCOL],
                                                max_size=None, close_timeout=1.0)
            except OSError:
                if time.monotonic() - t0 > self.connect_timeout or self._stop.is_set():
                    raise
                await asyncio.sleep(0.2)

    async def _main(self) -> None:
        ws = await self._connect()
        try:
            await self._subscribe_all(ws)
            if not self.read:   # a stalled viewer: keep the socket open, never read again
                while not self._stop.is_set():
                    await asyncio.sleep(0.1)
                return
            while not self._stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.2)
                except asyncio.TimeoutError:
                    continue
                if isinstance(frame, bytes):
                    if frame[:1] == bytes([OP_MESSAGE_DATA]):
                        sub_id, t, payload = parse_message_data(frame)
                        topic = self.channels[self.subscribed[sub_id]]['topic']
                        self.messages.setdefault(topic, []).append((t, payload))
                else:
                    await self._on_text(ws, json.loads(frame))
        finally:
            await ws.close()

    async def _subscribe_all(self, ws) -> None:
        """Read until ``min_channels`` are advertised, then subscribe to every one."""
        while len(self.channels) < self.min_channels and not self._stop.is_set():
            try:
                frame = await asyncio.wait_for(ws.recv(), 0.2)
            except asyncio.TimeoutError:
                continue
            if isinstance(frame, str):
                await self._on_text(ws, json.loads(frame), subscribe=False)
        await self._subscribe(ws, list(self.channels))

    async def _on_text(self, ws, msg: dict, subscribe: bool = True) -> None:
        if msg.get('op') == 'advertise':
            new = [c['id'] for c in msg['channels'] if c['id'] not in self.channels]
            for c in msg['channels']:
                self.channels[c['id']] = c
            if subscribe:
                await self._subscribe(ws, new)
        elif msg.get('op') == 'unadvertise':   # kept in ``channels``: a record of the run
            self.unadvertised.update(msg.get('channelIds', []))

    async def _subscribe(self, ws, channel_ids) -> None:
        subs = []
        for cid in channel_ids:
            if self.topics is not None and self.channels[cid]['topic'] not in self.topics:
                continue
            sid = len(self.subscribed) + 1
            self.subscribed[sid] = cid
            subs.append({'id': sid, 'channelId': cid})
        if subs:
            await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
