"""MCAP logs of the node's runs: ROS 2 schemas (`ros2msg`, with dependencies), CDR messages, written with
`mcap.writer.Writer`, readable without ROS (`mcap` + `mcap_ros2.decoder`).

Crash safety: the writer keeps small chunks and `flush_if_due()` (called on every write and by a 1 s wall timer of
the node) closes the open chunk and flushes the file to the operating system at least every `flush_period` seconds;
a SIGKILLed process therefore loses at most about that much data (the file then has no summary and footer:
`read_log` falls back to a sequential stream read and reports `truncated=True`). `close()` writes the summary and
the footer (a complete, indexed file). Not fsync'ed: a power cut may lose what the kernel had not written yet.
`recover_log(src, dst)` rewrites such a truncated file (or any readable one) into a complete MCAP.

Log times are non-decreasing over the whole file: `write` clamps a log_time earlier than the previous one to it
(a clock that stepped back) and counts it in `clamped`; the node gives every message the same clock's time of
writing, so in a normal run nothing is clamped.
"""

from __future__ import annotations

import errno
import os
import stat
import time
from dataclasses import dataclass, field

from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from .msgdefs import schema_text

__all__ = ["McapLog", "LogContents", "read_log", "recover_log", "LogError", "main_recover"]


class LogError(RuntimeError):
    """A missing, empty or corrupt MCAP log."""


class McapLog:
    """One MCAP file: `channel(topic, type_name)` registers a ROS 2 channel (and its schema, once per type),
    `write(channel_id, data, log_time_ns, publish_time_ns)` appends serialised CDR bytes."""

    def __init__(self, path: str, flush_period: float = 0.5, chunk_size: int = 64 * 1024,
                 compression: str = "zstd", metadata: dict | None = None, overwrite: bool = False):
        """overwrite False: FileExistsError if path exists (created exclusively, no race). Only a regular file is
        written: a FIFO, a device or a socket is refused (OSError EINVAL) without blocking (opened non-blocking,
        checked before it is truncated)."""
        d = os.path.dirname(os.path.abspath(path))
        try:
            os.makedirs(d, exist_ok=True)
        except FileExistsError:   # a part of the folder path is a file
            raise NotADirectoryError(errno.ENOTDIR, "a part of its folder path is not a folder", path) from None
        self.path = path
        flags = os.O_WRONLY | os.O_CREAT | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0) | (0 if overwrite else os.O_EXCL)
        fd = os.open(path, flags, 0o666)
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise OSError(errno.EINVAL, "not a regular file (a FIFO, a device or a socket)", path)
            os.set_blocking(fd, True)
            os.ftruncate(fd, 0)
            self._file = os.fdopen(fd, "wb")
        except BaseException:
            os.close(fd)
            raise
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=comp)
        self._writer.start(profile="ros2", library="hydro ros2_node")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence: dict[int, int] = {}
        self.counts: dict[str, int] = {}
        self._topic_of: dict[int, str] = {}
        self.flush_period = float(flush_period)
        self._last_log_time = 0
        self.clamped = 0          # messages whose log_time was raised to the previous one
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
        log_time_ns = int(log_time_ns)
        if log_time_ns < self._last_log_time:
            log_time_ns = self._last_log_time
            self.clamped += 1
        self._last_log_time = log_time_ns
        self._writer.add_message(channel_id=channel_id, log_time=log_time_ns, data=data,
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
    decode_error: str = ""      # the message's bytes did not decode with its schema (decoded stays None)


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
    DecoderFactory (m.decoded; a message whose bytes do not decode - a malformed input the node logged as
    received - keeps decoded None and says why in m.decode_error). topics: keep only these. Raises LogError for
    a missing file or one that is not MCAP."""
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
                        try:
                            m.decoded = dec(rec.data)
                        except Exception as exc:  # noqa: BLE001 - one bad message (a logged bad input)
                            m.decode_error = f"{type(exc).__name__}: {exc}"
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


def recover_log(src: str, dst: str, overwrite: bool = False) -> dict:
    """Rewrite the MCAP log src (complete, or cut short by a killed writer: its records up to the first damaged
    one) into a complete MCAP file dst - schemas, channels, metadata, the messages in non-decreasing log_time
    (stable), then summary, indexes and footer - readable by any MCAP reader (mcap's make_reader, rosbags).
    Written to dst + '.part' and renamed at the end (no half-written dst). Returns {messages, counts, truncated,
    error}. Raises LogError for an unreadable src, dst = src or an existing dst (unless overwrite)."""
    if os.path.exists(dst) and os.path.exists(src) and os.path.samefile(src, dst):
        raise LogError(f"output {dst!r} is the input file")
    if os.path.exists(dst) and not overwrite:
        raise LogError(f"output {dst!r} exists (not overwritten)")
    contents = read_log(src, decode=False)   # LogError for a missing, empty or foreign file
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with open(src, "rb") as f:                # the records themselves (ids, encodings, schema bytes)
        try:
            for rec in StreamReader(f, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    schemas.setdefault(rec.id, rec)
                elif isinstance(rec, Channel):
                    channels.setdefault(rec.id, rec)
        except Exception:  # the damaged tail, already reported by read_log
            pass
    by_topic = {ch.topic: ch for ch in channels.values()}
    part = dst + ".part"
    try:
        with open(part, "wb") as out:
            w = Writer(out, chunk_size=64 * 1024, compression=CompressionType.ZSTD)
            w.start(profile="ros2", library="hydro ros2_node (recovered)")
            sid = {old: w.register_schema(name=s.name, encoding=s.encoding, data=s.data)
                   for old, s in sorted(schemas.items())}
            cid = {old: w.register_channel(topic=c.topic, message_encoding=c.message_encoding,
                                           schema_id=sid.get(c.schema_id, 0), metadata=dict(c.metadata))
                   for old, c in sorted(channels.items())}
            for name, md in contents.metadata.items():
                w.add_metadata(name, md)
            for m in contents.messages:   # read_log sorted them by log_time (stable)
                w.add_message(channel_id=cid[by_topic[m.topic].id], log_time=m.log_time, data=m.data,
                              publish_time=m.publish_time, sequence=m.sequence)
            w.finish()
        os.replace(part, dst)
    finally:
        if os.path.exists(part):
            os.remove(part)
    return {"messages": len(contents.messages), "counts": dict(contents.counts), "truncated": contents.truncated,
            "error": contents.error}


def main_recover(argv=None) -> int:
    """ship-motion-recover IN.mcap OUT.mcap [--force]: a complete MCAP from a crash-truncated log."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="ship-motion-recover",
                                 description="Rewrite an MCAP log cut short by a crash (no summary, index or "
                                             "footer) into a complete MCAP file; a complete log is copied as is "
                                             "(re-indexed).")
    ap.add_argument("input", help="MCAP log (complete or truncated)")
    ap.add_argument("output", help="the complete MCAP file to write (must not exist unless --force)")
    ap.add_argument("--force", action="store_true", help="overwrite an existing output file")
    args = ap.parse_args(argv)
    try:
        r = recover_log(args.input, args.output, overwrite=args.force)
    except LogError as exc:
        print(f"ship-motion-recover: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"ship-motion-recover: error: {args.output!r}: {exc.strerror}", file=sys.stderr)
        return 2
    state = f"input truncated ({r['error'] or 'no footer'})" if r["truncated"] else "input was complete"
    print(f"ship-motion-recover: wrote {args.output}: {r['messages']} messages on {len(r['counts'])} topics; "
          f"{state}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main_recover())
