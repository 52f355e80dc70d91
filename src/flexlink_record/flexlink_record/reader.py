"""Reading a bag back: complete, truncated or damaged (no rclpy).

The file is read record by record with the ``mcap`` library's StreamReader, chunk by
chunk, so the reader needs neither the summary nor the footer: a bag whose recorder was
killed (no summary, a torn last chunk) still yields every message of its complete chunks;
a chunk that fails its CRC or does not decompress is skipped. Each such event becomes one
line in :attr:`BagReader.warnings` (the tools print them), never a traceback. A file that
is not MCAP raises :class:`NotMcapError`, whose text is a one-line message.

Messages are decoded with mcap-ros2-support's DecoderFactory from the bag's own schemas.
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.exceptions import EndOfFile
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap_ros2.decoder import DecoderFactory

from . import bag_metadata, qos_yaml
from .losses import RECORD as LOSSES_RECORD
from .storage import PARAMETERS_METADATA, RUN_METADATA

MAGIC = b"\x89MCAP0\r\n"


class NotMcapError(ValueError):
    """The path is not an MCAP bag (one-line message)."""


class BagContentError(ValueError):
    """The bag is MCAP but what it holds cannot be used as asked (one-line message)."""


@dataclass
class TopicInfo:
    name: str
    type: str
    message_encoding: str
    offered_qos_profiles: list[dict[str, Any]]
    type_hash: str
    schema: Schema | None
    channel_ids: list[int] = field(default_factory=list)
    message_count: int = 0


@dataclass(frozen=True)
class RawMessage:
    topic: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes


def bag_file(path: str | os.PathLike) -> Path:
    """The .mcap file of a bag path (a file, or a rosbag2 directory holding one)."""
    p = Path(path)
    if p.is_dir():
        files = sorted(p.glob("*.mcap"))
        if not files:
            raise NotMcapError(f"{p}: a directory without a .mcap file")
        if len(files) > 1:
            raise NotMcapError(f"{p}: {len(files)} .mcap files (split bags are not supported)")
        return files[0]
    if not p.exists():
        raise NotMcapError(f"{p}: no such file")
    with open(p, "rb") as f:
        head = f.read(len(MAGIC))
    if len(head) == 0:
        raise NotMcapError(f"{p}: empty file, not an MCAP bag")
    if head != MAGIC:
        raise NotMcapError(f"{p}: not an MCAP file (no MCAP magic at the start)")
    return p


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return text.splitlines()[0][:120] if text else ""


class BagReader:
    """Everything a bag holds, read once; ``warnings`` lists what could not be read."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = bag_file(path)
        self.warnings: list[str] = []
        self.profile = ""
        self.library = ""
        self.finalized = False  # footer read: the recorder closed the bag
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: dict[str, list[dict[str, str]]] = defaultdict(list)
        self.chunks_read = 0
        self.chunks_skipped = 0
        self.file_size = self.path.stat().st_size
        self._messages: list[tuple[int, int, int, int, bytes]] = []  # channel, log, pub, seq
        self._decoders = DecoderFactory()
        self._scan()
        self.topics = self._topics()

    # -- reading ------------------------------------------------------------------------
    def _scan(self) -> None:
        f = open(self.path, "rb")
        try:
            reader = StreamReader(f, emit_chunks=True, validate_crcs=False,
                                  record_size_limit=1 << 31)
            records = reader.records
            end = f.tell()  # end of the last complete record
            first = True
            after_header = 0  # records read after the header
            while True:
                try:
                    record = next(records)
                except StopIteration:
                    break
                except Exception as e:  # a damaged file fails in many ways: report, stop
                    if first:
                        raise NotMcapError(
                            f"{self.path}: not an MCAP bag: no valid header record after "
                            f"the MCAP magic ({type(e).__name__})") from None
                    if not (isinstance(e, EndOfFile) and end == self.file_size):
                        if after_header == 0:
                            raise NotMcapError(
                                f"{self.path}: not an MCAP bag: nothing readable after its "
                                f"header ({type(e).__name__} at byte {end})") from None
                        self._torn(end, e)
                    break
                if first and not isinstance(record, Header):
                    raise NotMcapError(f"{self.path}: not an MCAP bag: the first record after "
                                       f"the magic is a {type(record).__name__}, not a Header")
                after_header += 0 if first else 1
                first = False
                end = f.tell()
                if isinstance(record, Chunk):
                    self._chunk(record)
                else:
                    self._record(record)
        finally:
            f.close()
        if not self.finalized and not any("truncated" in w for w in self.warnings):
            self.warnings.append(
                f"{self.path.name}: no footer: the bag was not closed (recorder killed?); "
                f"read {len(self._messages)} messages from {self.chunks_read} complete chunks")
        if self.profile and self.profile != "ros2":
            self.warnings.append(f"{self.path.name}: MCAP profile {self.profile!r}, not 'ros2'")

    def _torn(self, offset: int, error: Exception) -> None:
        what = type(error).__name__
        self.warnings.append(
            f"{self.path.name}: truncated or corrupt after byte {offset} of {self.file_size} "
            f"({what}; {self.file_size - offset} bytes unreadable); read "
            f"{len(self._messages)} messages from {self.chunks_read} complete chunks, "
            "the rest is lost")

    def _chunk(self, chunk: Chunk) -> None:
        try:
            records = breakup_chunk(chunk, validate_crc=True)
        except Exception as e:  # a damaged chunk: zstd/lz4 errors have no common base
            self.chunks_skipped += 1
            self.warnings.append(
                f"{self.path.name}: skipped a damaged chunk of messages logged "
                f"{chunk.message_start_time}..{chunk.message_end_time} ns "
                f"({type(e).__name__}: {str(e)[:80]})")
            return
        self.chunks_read += 1
        for r in records:
            self._record(r)

    def _record(self, r: object) -> None:
        if isinstance(r, Message):
            self._messages.append((r.channel_id, r.log_time, r.publish_time, r.sequence,
                                   r.data))
        elif isinstance(r, Channel):
            self.channels[r.id] = r
        elif isinstance(r, Schema):
            self.schemas[r.id] = r
        elif isinstance(r, Metadata):
            self.metadata[r.name].append(dict(r.metadata))
        elif isinstance(r, Header):
            self.profile, self.library = r.profile, r.library
        elif isinstance(r, Footer):
            self.finalized = True

    def _topics(self) -> dict[str, TopicInfo]:
        counts: dict[int, int] = defaultdict(int)
        for m in self._messages:
            counts[m[0]] += 1
        unknown = sorted(set(counts) - set(self.channels))
        if unknown:
            self.warnings.append(
                f"{self.path.name}: {sum(counts[c] for c in unknown)} messages on channels "
                f"{unknown} whose definition was lost; they are ignored")
        topics: dict[str, TopicInfo] = {}
        for cid, ch in sorted(self.channels.items()):
            schema = self.schemas.get(ch.schema_id)
            info = topics.get(ch.topic)
            if info is None:
                try:
                    qos = qos_yaml.parse_profiles(ch.metadata.get("offered_qos_profiles", ""))
                except ValueError as e:
                    self.warnings.append(f"{ch.topic}: unreadable offered_qos_profiles: {e}")
                    qos = []
                info = topics[ch.topic] = TopicInfo(
                    ch.topic, schema.name if schema else "", ch.message_encoding, qos,
                    ch.metadata.get("topic_type_hash", ""), schema)
            info.channel_ids.append(cid)
            info.message_count += counts.get(cid, 0)
        return topics

    # -- queries ------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics.values())

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None, sort: bool = True) -> Iterator[RawMessage]:
        """Messages of the selected topics (all: None), log_time in [start_ns, end_ns),
        in log_time order (stable) or, with sort=False, in file order."""
        wanted = None if topics is None else set(topics)
        by_channel = {cid: ch.topic for cid, ch in self.channels.items()
                      if wanted is None or ch.topic in wanted}
        lo = -1 if start_ns is None else start_ns
        hi = 1 << 64 if end_ns is None else end_ns
        selected = [m for m in self._messages
                    if m[0] in by_channel and lo <= m[1] < hi]
        if sort:
            selected.sort(key=lambda m: m[1])
        for cid, log, pub, seq, data in selected:
            yield RawMessage(by_channel[cid], log, pub, seq, data)

    def decoder(self, topic: str) -> Callable[[bytes], Any]:
        """bytes → decoded message (mcap-ros2-support), from the topic's schema text (no
        module is imported); a schema it cannot use raises BagContentError."""
        info = self.topics[topic]
        if info.schema is None:
            raise BagContentError(f"{topic}: no schema in the bag")
        try:
            dec = self._decoders.decoder_for(info.message_encoding, info.schema)
        except Exception as e:  # a crafted schema text fails the parser in many ways
            raise BagContentError(f"{topic}: unusable schema {info.type!r}: "
                                  f"{type(e).__name__}: {_first_line(e)}") from None
        if dec is None:
            raise BagContentError(f"{topic}: cannot decode {info.message_encoding!r} with "
                                  f"schema encoding {info.schema.encoding!r}")
        return dec

    def decoded(self, topic: str, sort: bool = True) -> Iterator[tuple[RawMessage, Any]]:
        """The topic's messages, decoded; one that does not decode with the schema is left
        out and counted (one line in ``warnings`` once the iteration ends)."""
        dec = self.decoder(topic)
        bad = 0
        first = ""
        for m in self.messages([topic], sort=sort):
            try:
                msg = dec(m.data)
            except Exception as e:  # CDR that does not match its schema
                bad += 1
                first = first or f"{type(e).__name__}: {_first_line(e)}"
                continue
            yield m, msg
        if bad:
            self.warnings.append(f"{topic}: {bad} messages do not decode with the bag's "
                                 f"schema and are left out ({first})")

    def log_time_range(self) -> tuple[int, int]:
        if not self._messages:
            return 0, 0
        times = [m[1] for m in self._messages if m[0] in self.channels]
        return (min(times), max(times)) if times else (0, 0)

    # -- metadata -----------------------------------------------------------------------
    def rosbag2_metadata(self) -> dict[str, Any] | None:
        recs = self.metadata.get(bag_metadata.METADATA_RECORD)
        if not recs:
            return None
        try:
            return bag_metadata.parse(recs[-1][bag_metadata.METADATA_KEY])
        except (KeyError, ValueError) as e:
            self.warnings.append(f"unreadable rosbag2 metadata record: {e}")
            return None

    def run_metadata(self) -> dict[str, str]:
        """The flexlink.run record (later records update earlier ones)."""
        out: dict[str, str] = {}
        for rec in self.metadata.get(RUN_METADATA, []):
            out.update(rec)
        return out

    def recorded_losses(self) -> dict[str, dict[str, Any]] | None:
        """The recorder's count of lost messages per topic (losses.py), or None if the bag
        has no such record (not closed by the recorder, or written by another tool)."""
        import yaml

        recs = self.metadata.get(LOSSES_RECORD)
        if not recs:
            return None
        try:
            data = yaml.safe_load(recs[-1].get("losses", "")) or {}
        except yaml.YAMLError as e:
            self.warnings.append(f"unreadable {LOSSES_RECORD} record: {_first_line(e)}")
            return None
        if not isinstance(data, dict):
            self.warnings.append(f"unreadable {LOSSES_RECORD} record: not a map")
            return None
        return {str(t): v for t, v in data.items() if isinstance(v, dict)}

    def node_parameters(self) -> dict[str, dict[str, Any]]:
        """{fully qualified node name: {parameter: value}} as recorded."""
        import yaml

        out: dict[str, dict[str, Any]] = {}
        for rec in self.metadata.get(PARAMETERS_METADATA, []):
            try:
                out[rec["node"]] = yaml.safe_load(rec.get("parameters", "{}")) or {}
            except (KeyError, yaml.YAMLError) as e:
                self.warnings.append(f"unreadable parameters record: {e}")
        return out
