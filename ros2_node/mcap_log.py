"""MCAP logs of the node's runs: ROS 2 schemas (`ros2msg`, with dependencies), CDR messages, written with
`mcap.writer.Writer`, readable without ROS (`mcap` + `mcap_ros2.decoder`).

Crash safety: the writer keeps small chunks and `flush_if_due()` (called on every write and by a 1 s wall timer of
the node) closes the open chunk and flushes the file to the operating system at least every `flush_period` seconds;
a SIGKILLed process therefore loses at most about that much data (the file then has no summary and footer:
`read_log` falls back to a sequential stream read and reports `truncated=True`). `close()` writes the summary and
the footer (a complete, indexed file). Not fsync'ed: a power cut may lose what the kernel had not written yet.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from .msgdefs import schema_text

__all__ = ["McapLog", "LogContents", "read_log", "LogError"]


class LogError(RuntimeError):
    """A missing, empty or corrupt MCAP log."""


class McapLog:
    """One MCAP file: `channel(topic, type_name)` registers a ROS 2 channel (and its schema, once per type),
    `write(channel_id, data, log_time_ns, publish_time_ns)` appends serialised CDR bytes."""

    def __init__(self, path: str, flush_period: float = 0.5, chunk_size: int = 64 * 1024,
                 compression: str = "zstd", metadata: dict | None = None):
        d = os.path.dirname(os.path.abspath(path))
        os.makedirs(d, exist_ok=True)
        self.path = path
        self._file = open(path, "wb")
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=comp)
        self._writer.start(profile="ros2", library="hydro ros2_node")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence: dict[int, int] = {}
        self.counts: dict[str, int] = {}
        self._topic_of: dict[int, str] = {}
        self.flush_period = float(flush_period)
        self._last_flush = time.monotonic()
        self.closed = False
        if metadata:
            self._writer.add_metadata("ship_motion", {str(k): str(v) for k, v in metadata.items()})
        self._file.flush()

    def channel(self, topic: str, type_name: str) -> int:
        cid = self._channels.get(topic)
        if cid is not None:
            return cid
        sid = self._schemas.get(type_name)
        if sid is None:
            sid = self._writer.register_schema(name=type_name, encoding="ros2msg",
                                               data=schema_text(type_name).encode())
            self._schemas[type_name] = sid
        cid = self._writer.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
        self._channels[topic] = cid
        self._sequence[cid] = 0
        self._topic_of[cid] = topic
        self.counts[topic] = 0
        return cid

    def write(self, channel_id: int, data: bytes, log_time_ns: int, publish_time_ns: int | None = None):
        if self.closed:
            return
        seq = self._sequence[channel_id] = self._sequence[channel_id] + 1
        self._writer.add_message(channel_id=channel_id, log_time=int(log_time_ns), data=data,
                                 publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
                                 sequence=seq)
        self.counts[self._topic_of[channel_id]] += 1
        self.flush_if_due()

    def flush_if_due(self):
        now = time.monotonic()
        if not self.closed and now - self._last_flush >= self.flush_period:
            self.flush()

    def flush(self):
        """Close the open chunk and hand everything to the operating system."""
        if self.closed:
            return
        self._writer.flush()
        self._last_flush = time.monotonic()

    def close(self):
        """Write the summary and footer and close the file (idempotent)."""
        if self.closed:
            return
        self._writer.finish()
        self._file.flush()
        self._file.close()
        self.closed = True


@dataclass
class LogMessage:
    topic: str
    type_name: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes
    decoded: object = None


@dataclass
class LogContents:
    """What `read_log` found: messages in log-time order, per-topic counts and types, the file's metadata, and
    whether the file ended before its footer (a killed writer)."""

    path: str
    messages: list = field(default_factory=list)
    topics: dict = field(default_factory=dict)      # topic -> type name
    counts: dict = field(default_factory=dict)      # topic -> number of messages
    metadata: dict = field(default_factory=dict)    # name -> {key: value}
    truncated: bool = False
    error: str = ""

    def of(self, topic: str) -> list:
        return [m for m in self.messages if m.topic == topic]

    @property
    def start_ns(self) -> int:
        return self.messages[0].log_time if self.messages else 0

    @property
    def end_ns(self) -> int:
        return self.messages[-1].log_time if self.messages else 0


def read_log(path: str, topics=None, decode: bool = True) -> LogContents:
    """Read an MCAP log sequentially (works for complete files and for files cut short by a crash; the
    messages of a partly written last chunk are lost). decode: also decode every message with mcap_ros2's
    DecoderFactory (m.decoded). topics: keep only these. Raises LogError for a missing file or one that is not
    MCAP."""
    from mcap_ros2.decoder import DecoderFactory

    if not os.path.isfile(path):
        raise LogError(f"MCAP log {path!r}: no such file")
    if os.path.getsize(path) == 0:
        raise LogError(f"MCAP log {path!r} is empty")
    wanted = None if topics is None else set(topics)
    out = LogContents(path=path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    factory = DecoderFactory()
    decoders: dict[int, object] = {}
    footer_seen = False
    with open(path, "rb") as f:
        reader = StreamReader(f, validate_crcs=True)
        try:
            for rec in reader.records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    if wanted is None or rec.topic in wanted:
                        sch = schemas.get(rec.schema_id)
                        out.topics[rec.topic] = sch.name if sch else ""
                        out.counts.setdefault(rec.topic, 0)
                elif isinstance(rec, Metadata):
                    out.metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None:
                        raise LogError(f"MCAP log {path!r}: message on unknown channel {rec.channel_id}")
                    if wanted is not None and ch.topic not in wanted:
                        continue
                    sch = schemas.get(ch.schema_id)
                    m = LogMessage(ch.topic, sch.name if sch else "", rec.log_time, rec.publish_time, rec.sequence,
                                   rec.data)
                    if decode:
                        dec = decoders.get(ch.id)
                        if dec is None:
                            dec = decoders[ch.id] = factory.decoder_for(ch.message_encoding, sch)
                        if dec is None:
                            raise LogError(f"MCAP log {path!r}: cannot decode topic {ch.topic} "
                                           f"({ch.message_encoding}, schema {sch.name if sch else None})")
                        m.decoded = dec(rec.data)
                    out.messages.append(m)
                    out.counts[ch.topic] = out.counts.get(ch.topic, 0) + 1
            footer_seen = True
        except LogError:
            raise
        except Exception as exc:  # a cut-off record or chunk, a bad CRC: keep what was read
            if not out.messages and not channels:
                raise LogError(f"MCAP log {path!r} is not a readable MCAP file: {exc}") from None
            out.truncated = True
            out.error = f"{type(exc).__name__}: {exc}"
    if footer_seen is False and not out.truncated:
        out.truncated = True
    out.messages.sort(key=lambda m: m.log_time)  # stable: same-time messages keep their file order
    return out
