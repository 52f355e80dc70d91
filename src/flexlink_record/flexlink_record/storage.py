"""The MCAP storage of a recording: the layout `ros2 bag record -s mcap` writes (no rclpy).

Built on the ``mcap`` library's Writer (no hand-written MCAP). What goes into the file:

* header profile ``ros2``; one Schema per message type (name ``pkg/msg/Type``, encoding
  ``ros2msg``, the full definition text of :mod:`schema`); one Channel per topic (message
  encoding ``cdr``, metadata ``offered_qos_profiles`` in rosbag2's YAML and
  ``topic_type_hash``);
* Message records: the CDR bytes as received, log_time = receive time, publish_time = the
  header stamp where the type has one (else the sender's source timestamp);
* Metadata records: the run's own (``flexlink.run``, ``flexlink.parameters``, written as
  soon as known) and, on close, ``rosbag2`` / ``serialized_metadata`` (bag_metadata.py);
* chunks compressed with zstd (or lz4), with message indexes, and the summary on close.

Flush policy (what survives SIGKILL): a chunk is closed, and written through to the
kernel, when it holds ``chunk_size`` bytes or when ``flush_period`` seconds have passed
since the last one (:meth:`BagWriter.tick` is called at least that often by the recorder).
A killed recorder therefore loses at most the last ``flush_period`` seconds; every complete
chunk before it stays readable (reader.py reads a file without summary or with a torn
tail). Metadata records are flushed at once.

Output: a path ending in ``.mcap`` is one bare MCAP file (what rosbags 0.11.9 and
`ros2 bag info FILE.mcap` open); any other path is a rosbag2 directory holding
``<dir name>_0.mcap`` and a ``metadata.yaml``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, IndexType, Writer

from . import bag_metadata, qos_yaml
from .bag_metadata import TopicRecord
from .schema import MESSAGE_ENCODING, SCHEMA_ENCODING, full_type, message_definition

PROFILE = "ros2"
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
RUN_METADATA = "flexlink.run"
PARAMETERS_METADATA = "flexlink.parameters"
# Per-record framing the chunk holds besides the payload (opcode, lengths, times, index).
_RECORD_OVERHEAD = 31 + 16


def _library() -> str:
    try:
        mcap_version = version("mcap")
    except PackageNotFoundError:  # pragma: no cover
        mcap_version = "?"
    return f"flexlink_record/{project_version()}; mcap-python/{mcap_version}"


def parameters_yaml(values: Mapping[str, Any]) -> str:
    """A node's parameters as stored in a ``flexlink.parameters`` record."""
    return yaml.safe_dump(dict(values), sort_keys=True, default_flow_style=None)


def project_version() -> str:
    try:
        return version("flexlink_record")
    except PackageNotFoundError:
        return "0.1.0"


@dataclass(frozen=True)
class WriterOptions:
    compression: str = "zstd"
    chunk_size: int = 1 << 20  # bytes of messages per chunk (before compression)
    flush_period: float = 0.5  # s: the longest a message waits in an open chunk

    def __post_init__(self) -> None:
        if self.compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {sorted(COMPRESSIONS)}, "
                             f"got {self.compression!r}")
        if not isinstance(self.chunk_size, int) or self.chunk_size < 1024:
            raise ValueError(f"chunk_size must be an integer >= 1024 bytes, "
                             f"got {self.chunk_size!r}")
        if not (self.flush_period > 0 and self.flush_period <= 60):
            raise ValueError(f"flush_period must be in (0, 60] s, got {self.flush_period!r}")


def resolve_output(path: str | os.PathLike) -> tuple[Path, Path | None]:
    """(the .mcap file, the rosbag2 directory or None) for an output path."""
    p = Path(path)
    if p.suffix == ".mcap":
        return p, None
    return p / f"{p.name}_0.mcap", p


class WriteFailed(RuntimeError):
    """The bag could not be written (disk full, file size limit, I/O error): one line
    saying so and what the file still holds. The writer writes nothing more."""


class BagWriter:
    """One MCAP bag being written; every method is called from one thread at a time.

    The first failed write (an OSError: ENOSPC, EFBIG, EIO) raises :class:`WriteFailed`;
    from then on every call is a no-op (messages are counted in ``dropped``) and
    :meth:`close` only closes the descriptor: the file keeps its complete chunks, which
    reader.py reads, and a torn tail, which it reports.
    """

    def __init__(self, path: str | os.PathLike, options: WriterOptions | None = None,
                 overwrite: bool = False) -> None:
        self.options = options or WriterOptions()
        self.file_path, self.directory = resolve_output(path)
        if self.directory is not None:
            if self.directory.exists() and not overwrite:
                raise FileExistsError(f"output directory {self.directory} exists")
            self.directory.mkdir(parents=True, exist_ok=True)
        else:
            self.file_path.parent.mkdir(parents=True, exist_ok=True)
        mode = "wb" if overwrite else "xb"
        try:
            self._stream = open(self.file_path, mode)
        except FileExistsError:
            raise FileExistsError(f"output file {self.file_path} exists") from None
        self._writer = Writer(
            self._stream, chunk_size=1 << 62,  # chunks are closed by our policy, below
            compression=COMPRESSIONS[self.options.compression], index_types=IndexType.ALL,
            repeat_channels=True, repeat_schemas=True, use_chunking=True,
            use_statistics=True, use_summary_offsets=True, enable_crcs=True)
        self._writer.start(profile=PROFILE, library=_library())
        self._stream.flush()
        self._schemas: dict[str, int] = {}
        self._topics: dict[int, TopicRecord] = {}
        self._pending = 0
        self._last_flush = time.monotonic()
        self._start_ns: int | None = None
        self._end_ns = 0
        self.bytes_in = 0
        self.closed = False
        self.failed: WriteFailed | None = None
        self.dropped = 0
        self._flushed_messages = 0  # messages in chunks handed to the kernel
        self._written = 0

    # -- layout -------------------------------------------------------------------------
    def add_topic(self, name: str, type_name: str,
                  offered_qos_profiles: list[dict[str, Any]] | None = None,
                  type_hash: str = "", definition: str | None = None) -> int:
        """Register a topic (its schema once per type); returns the channel id."""
        type_name = full_type(type_name)
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            text = definition if definition is not None else message_definition(type_name)
            schema_id = self._writer.register_schema(
                name=type_name, encoding=SCHEMA_ENCODING, data=text.encode())
            self._schemas[type_name] = schema_id
        profiles = list(offered_qos_profiles or [])
        channel_id = self._writer.register_channel(
            topic=name, message_encoding=MESSAGE_ENCODING, schema_id=schema_id,
            metadata={"offered_qos_profiles": qos_yaml.dump_profiles(profiles),
                      "topic_type_hash": type_hash})
        self._topics[channel_id] = TopicRecord(name, type_name, profiles, type_hash)
        return channel_id

    def _failed(self, e: OSError) -> WriteFailed:
        if self.failed is None:
            self.failed = WriteFailed(
                f"cannot write {self.file_path}: {e.strerror or e} (after "
                f"{self._safe_size()} bytes); the bag keeps the messages of its complete "
                f"chunks (at least {self._flushed_messages}), the rest is lost")
        return self.failed

    def _safe_size(self) -> int:
        try:
            return os.path.getsize(self.file_path)
        except OSError:
            return 0

    def write(self, channel_id: int, log_time: int, publish_time: int, data: bytes,
              sequence: int = 0) -> None:
        if self.failed is not None:
            self.dropped += 1
            return
        try:
            self._writer.add_message(channel_id=channel_id, log_time=log_time, data=data,
                                     publish_time=publish_time,
                                     sequence=sequence & 0xFFFFFFFF)
        except OSError as e:
            self.dropped += 1
            raise self._failed(e) from None
        self._written += 1
        self._topics[channel_id].message_count += 1
        if self._start_ns is None or log_time < self._start_ns:
            self._start_ns = log_time
        if log_time > self._end_ns:
            self._end_ns = log_time
        n = len(data)
        self.bytes_in += n
        self._pending += n + _RECORD_OVERHEAD
        if self._pending >= self.options.chunk_size:
            self.flush()

    def tick(self) -> None:
        """Close the open chunk if it is older than flush_period (call at least that often)."""
        if self._pending and time.monotonic() - self._last_flush >= self.options.flush_period:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and hand everything written so far to the kernel."""
        if self.failed is not None:
            return
        try:
            self._writer.flush()
            self._stream.flush()
        except OSError as e:
            raise self._failed(e) from None
        self._flushed_messages = self._written
        self._pending = 0
        self._last_flush = time.monotonic()

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """An MCAP Metadata record (written at once, between chunks)."""
        if self.failed is not None:
            return
        try:
            self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})
            self._stream.flush()
        except OSError as e:
            raise self._failed(e) from None

    # -- state --------------------------------------------------------------------------
    @property
    def unwritten(self) -> int:
        """Messages given to :meth:`write` that are not in a complete chunk of the file
        (after a failure: the open chunk's and every one since)."""
        return self._written - self._flushed_messages + self.dropped

    def counts(self) -> dict[str, int]:
        return {t.name: t.message_count for t in self._topics.values()}

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self._topics.values())

    def size(self) -> int:
        return self._stream.tell()

    # -- end ----------------------------------------------------------------------------
    def close(self, custom_data: Mapping[str, str] | None = None) -> dict[str, Any]:
        """Write the rosbag2 metadata record, the summary and the footer; returns the
        bag metadata map."""
        if self.closed:
            raise RuntimeError("bag already closed")
        if self.failed is None:
            try:
                return self._close(custom_data)
            except OSError as e:
                self._failed(e)
        self.closed = True
        try:
            self._stream.close()  # the raw file is closed even when the flush fails
        except OSError:
            pass
        raise self.failed

    def _close(self, custom_data: Mapping[str, str] | None) -> dict[str, Any]:
        start = self._start_ns or 0
        meta = bag_metadata.bag_metadata(
            list(self._topics.values()), self.file_path.name, start, self._end_ns,
            custom_data=custom_data)
        self._writer.flush()
        self._writer.add_metadata(bag_metadata.METADATA_RECORD,
                                  {bag_metadata.METADATA_KEY: bag_metadata.dump(meta)})
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        self.closed = True
        if self.directory is not None:
            (self.directory / "metadata.yaml").write_text(bag_metadata.metadata_yaml(meta))
        return meta
