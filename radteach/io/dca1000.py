"""TI DCA1000 raw ADC captures (.bin) and UDP recordings → complex ADC cubes, and the inverse.

A capture is a stream of little-endian int16 values from the radar's two LVDS lanes. Within a frame
the samples follow loop → chirp (chirpCfg order, i.e. TX slot) → RX (all N samples of one RX, then
the next) → sample, so a frame reshapes to ``[loops, tx, rx, samples]`` and a capture to
``[frames, loops, tx, rx, samples]`` (DESIGN.md, "Arrays"). Each complex sample is two int16 values
(I, Q) whose position depends on the LVDS order (`LVDS_ORDERS`):

- ``IIQQ``: I(n) I(n+1) Q(n) Q(n+1): mmWave Studio captures;
- ``QQII``: Q(n) Q(n+1) I(n) I(n+1): SDK demo firmware streaming (``adcbufCfg`` sampleSwap 1);
- ``IQIQ``: I(n) Q(n) I(n+1) Q(n+1): files saved by TI's DCA1000 CLI with its default reordering.

Captures are memory-mapped and read a chunk of frames at a time, never whole. mmWave Studio splits a
capture into 1 GB files ``<name>_0.bin``, ``<name>_1.bin``, ...; passing the ``_0`` file (or a list)
reads them as one stream, frames straddling file boundaries included.

A UDP recording is the DCA1000's data packets written one after the other: each packet is a 4-byte
LE sequence number, a 6-byte LE count of the bytes sent before it, then its payload. `reassemble_udp`
places payloads by that byte count (reordered and duplicate packets are harmless) and zero-fills the
bytes of lost packets. No signal processing happens here.
"""

from __future__ import annotations

import os
import re
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from radteach.errors import ConfigError, DataFormatError, RadteachWarning
from radteach.io.ti_cfg import RadarConfig

LVDS_ORDERS = ("IIQQ", "QQII", "IQIQ")

PathLike = str | os.PathLike
CapturePath = PathLike | Sequence[PathLike]

_SPLIT_NAME = re.compile(r"^(?P<stem>.+)_(?P<index>\d+)\.bin$", re.IGNORECASE)
_UDP_HEADER = 10  # 4-byte sequence number + 6-byte byte count
_UDP_MAX_PAYLOAD = 65_536  # a UDP datagram holds at most 65,507 bytes; DCA1000 packets hold ≤ 1,462
_WRITE_CHUNK_SAMPLES = 1 << 20  # complex samples encoded per write in write_frames


# ---------------------------------------------------------------------- LVDS sample order


def _check_order(order: object) -> str:
    if not isinstance(order, str) or order.upper() not in LVDS_ORDERS:
        raise ConfigError(f"LVDS order is {order!r}, expected one of {', '.join(LVDS_ORDERS)}")
    return order.upper()


def decode_lvds(raw: np.ndarray, *, order: str) -> np.ndarray:
    """Decode int16 values of a 2-lane LVDS stream into complex samples.

    Args:
        raw: integer array (any shape, read flat) of int16 values as they lie in the stream; its
            length must be a multiple of 4 (one group = two complex samples).
        order: one of `LVDS_ORDERS` (``IIQQ``, ``QQII``, ``IQIQ``), see the module docstring.

    Returns:
        complex64 ``[len(raw) // 2]``, the samples in stream order, in ADC counts.
    """
    order = _check_order(order)
    raw = np.asarray(raw)
    if raw.dtype.kind not in "iu":
        raise DataFormatError(f"LVDS stream has dtype {raw.dtype}, expected int16 values")
    flat = raw.reshape(-1)
    if flat.size % 4:
        raise DataFormatError(
            f"LVDS stream has {flat.size} int16 values, expected a multiple of 4 (two complex samples "
            "per group of four)"
        )
    out = np.empty(flat.size // 2, dtype=np.complex64)
    if order == "IQIQ":
        pairs = flat.reshape(-1, 2)
        out.real[...] = pairs[:, 0]
        out.imag[...] = pairs[:, 1]
    else:
        groups = flat.reshape(-1, 4)
        first, second = groups[:, 0:2], groups[:, 2:4]
        i, q = (first, second) if order == "IIQQ" else (second, first)
        o = out.reshape(-1, 2)
        o.real[...] = i
        o.imag[...] = q
    return out


def _to_int16(values: np.ndarray) -> np.ndarray:
    """Round to the nearest integer (half to even), clip to the int16 range; NaN becomes 0."""
    v = np.rint(np.nan_to_num(np.asarray(values, dtype=np.float64), nan=0.0))
    return np.clip(v, -32768, 32767).astype("<i2")


def encode_lvds(samples: np.ndarray, *, order: str) -> np.ndarray:
    """The inverse of `decode_lvds`: complex samples (read flat) → little-endian int16 stream values.

    Real and imaginary parts are rounded to the nearest integer (half to even) and clipped to
    [-32768, 32767]. Returns ``<i2 [2 · samples.size]``; ``samples.size`` must be even.
    """
    order = _check_order(order)
    x = np.asarray(samples).reshape(-1)
    if x.size % 2:
        raise DataFormatError(
            f"{x.size} complex samples, expected an even number (LVDS groups hold two samples)"
        )
    re_, im = _to_int16(x.real), _to_int16(x.imag)
    out = np.empty(2 * x.size, dtype="<i2")
    if order == "IQIQ":
        out[0::2], out[1::2] = re_, im
    else:
        groups = out.reshape(-1, 4)
        first, second = (re_, im) if order == "IIQQ" else (im, re_)
        groups[:, 0:2] = first.reshape(-1, 2)
        groups[:, 2:4] = second.reshape(-1, 2)
    return out


# ---------------------------------------------------------------------- capture files


def capture_files(path: CapturePath) -> list[Path]:
    """The files of one capture, in stream order.

    ``path`` is one .bin file, a list of files (read in the given order), or a file named
    ``<name>_0.bin`` whose siblings ``<name>_1.bin``, ``<name>_2.bin``, ... (mmWave Studio's 1 GB
    split) are gathered in numeric order. Raises `DataFormatError` for a missing file or a gap in the
    numbering.
    """
    if isinstance(path, (str, os.PathLike)):
        files = [Path(path)]
        match = _SPLIT_NAME.match(files[0].name)
        if match and int(match["index"]) == 0 and files[0].is_file():
            stem = match["stem"]
            siblings: dict[int, Path] = {}
            for p in files[0].parent.iterdir():
                m = _SPLIT_NAME.match(p.name)
                if m and m["stem"] == stem and p.is_file():
                    siblings.setdefault(int(m["index"]), p)
            for index in range(max(siblings) + 1):
                if index not in siblings:
                    missing = files[0].with_name(f"{stem}_{index}.bin")
                    raise DataFormatError(
                        f"{missing}: file not found, expected split file {index} of the capture "
                        f"{files[0]} (siblings up to _{max(siblings)}.bin exist)"
                    )
            files = [siblings[i] for i in range(len(siblings))]
    else:
        files = [Path(p) for p in path]
        if not files:
            raise DataFormatError("capture: empty list of files, expected at least one .bin file")
    for p in files:
        if not p.exists():
            raise DataFormatError(f"{p}: file not found, expected a DCA1000 raw ADC capture (.bin)")
        if not p.is_file():
            raise DataFormatError(f"{p}: is not a file, expected a DCA1000 raw ADC capture (.bin)")
    return files


@dataclass(frozen=True)
class CaptureInfo:
    """Size bookkeeping of a capture for one cfg.

    Attributes:
        files: the capture's files in stream order.
        file_bytes: size of each file (bytes).
        total_bytes: sum of ``file_bytes``.
        bytes_per_frame: the cfg's raw bytes per frame.
        num_frames: whole frames in the capture.
        tail_bytes: bytes of the trailing partial frame (dropped on reading).
    """

    files: tuple[Path, ...]
    file_bytes: tuple[int, ...]
    total_bytes: int
    bytes_per_frame: int
    num_frames: int
    tail_bytes: int

    @property
    def where(self) -> str:
        """The capture's name for messages."""
        extra = f" (+{len(self.files) - 1} split files)" if len(self.files) > 1 else ""
        return f"{self.files[0]}{extra}"


def _check_cfg(cfg: RadarConfig, order: str | None) -> str:
    """Validate that raw captures of ``cfg`` can be read in ``order``; returns the order to use."""
    if not cfg.adc_complex:
        line = next((f":{c.line}" for c in cfg.commands if c.name.lower() == "adcbufcfg"), "")
        raise ConfigError(
            f"{cfg.path}{line}: adcbufCfg adcOutputFmt is 1 (real ADC samples), expected 0 (complex); "
            "real ADC captures are not supported"
        )
    order = _check_order(cfg.default_lvds_order if order is None else order)
    if order != "IQIQ" and cfg.samples_per_frame % 2:
        raise ConfigError(
            f"{cfg.path}: a frame holds {cfg.samples_per_frame} complex samples (odd), expected an even "
            f"number for LVDS order {order} (groups of two samples)"
        )
    return order


def capture_info(path: CapturePath, cfg: RadarConfig) -> CaptureInfo:
    """Files, sizes and frame count of a capture; raises `DataFormatError` if no frame fits.

    A capture must hold at least one frame (``cfg.bytes_per_frame`` bytes) and a whole number of
    complex int16 samples (a multiple of 4 bytes); a trailing partial frame is counted in
    ``tail_bytes``.
    """
    files = capture_files(path)
    sizes = tuple(p.stat().st_size for p in files)
    total, bpf = sum(sizes), cfg.bytes_per_frame
    info = CaptureInfo(tuple(files), sizes, total, bpf, total // bpf, total % bpf)
    if total < bpf or total % 4:
        reason = "less than one frame" if total < bpf else "not whole complex int16 samples of 4 bytes"
        raise DataFormatError(
            f"{info.where}: {total} bytes, expected a multiple of bytes_per_frame={bpf} "
            f"(frame {list(cfg.cube_shape)} [loops, tx, rx, samples] of complex int16; {reason})"
        )
    return info


def count_frames(path: CapturePath, cfg: RadarConfig) -> int:
    """Number of whole frames in a capture (a trailing partial frame is not counted)."""
    return capture_info(path, cfg).num_frames


def frame_timestamps(
    cfg: RadarConfig, num_frames: int, t0: float = 0.0, *, start_frame: int = 0
) -> np.ndarray:
    """Start time of each frame (s): ``t0 + frameTriggerDelay + i · framePeriodicity``.

    Returns float64 ``[num_frames]`` for frames ``start_frame .. start_frame + num_frames - 1``.
    """
    if num_frames < 0:
        raise ConfigError(f"frame_timestamps: num_frames is {num_frames}, expected ≥ 0")
    i = np.arange(start_frame, start_frame + num_frames, dtype=np.float64)
    return t0 + cfg.frame.trigger_delay_s + i * cfg.frame_period_s


class _Stream:
    """Byte stream over the files of a capture.

    Each read maps only the bytes it needs (a short-lived np.memmap per file piece) and copies them
    out, so the pages of frames already processed are unmapped and never pile up in the process's
    resident memory, however large the capture.
    """

    def __init__(self, files: Sequence[Path], sizes: Sequence[int]):
        self.files = list(files)
        self.sizes = list(sizes)
        self.starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)

    def read(self, start: int, count: int) -> np.ndarray:
        """Bytes ``[start, start + count)`` of the stream as a new uint8 array."""
        out = np.empty(count, dtype=np.uint8)
        stop = start + count
        first = int(np.searchsorted(self.starts, start, side="right")) - 1
        for k in range(max(first, 0), len(self.files)):
            lo, hi = int(self.starts[k]), int(self.starts[k + 1])
            if lo >= stop:
                break
            a, b = max(start, lo), min(stop, hi)
            if b <= a:
                continue
            piece = np.memmap(self.files[k], dtype=np.uint8, mode="r", offset=a - lo, shape=(b - a,))
            out[a - start : b - start] = piece
            del piece  # unmap now
        return out

    def close(self) -> None:
        self.files = []


def _check_range(
    chunk_frames: int, start_frame: int, max_frames: int | None, num_frames: int, where: str
) -> None:
    if chunk_frames < 1:
        raise ConfigError(f"read_frames: chunk_frames is {chunk_frames}, expected ≥ 1")
    if max_frames is not None and max_frames < 0:
        raise ConfigError(f"read_frames: max_frames is {max_frames}, expected ≥ 0 or None")
    if not 0 <= start_frame < num_frames:
        raise ConfigError(
            f"{where}: start_frame is {start_frame}, expected 0 to {num_frames - 1} "
            f"(the capture has {num_frames} frames)"
        )


def read_frames(
    path: CapturePath,
    cfg: RadarConfig,
    *,
    order: str | None = None,
    chunk_frames: int = 16,
    start_frame: int = 0,
    max_frames: int | None = None,
) -> Iterator[np.ndarray]:
    """Read a raw ADC capture a chunk of frames at a time.

    Args:
        path: one .bin file, a list of files, or a ``<name>_0.bin`` split capture (`capture_files`).
        cfg: the chirp configuration the capture was made with (complex ADC only).
        order: LVDS sample order (`LVDS_ORDERS`); default ``cfg.default_lvds_order``.
        chunk_frames: frames per yielded array.
        start_frame: first frame to read.
        max_frames: read at most this many frames (None: to the end).

    Yields:
        complex64 ``[n, loops, tx, rx, samples]`` with ``n ≤ chunk_frames``, in ADC counts.

    The files are memory-mapped; only the current chunk is decoded into memory. Size errors,
    a missing file and bad arguments are raised on the call, not on the first iteration; a trailing
    partial frame is reported with a `RadteachWarning` and dropped.
    """
    order = _check_cfg(cfg, order)
    info = capture_info(path, cfg)
    _check_range(chunk_frames, start_frame, max_frames, info.num_frames, info.where)
    if info.tail_bytes:
        warnings.warn(
            f"{info.where}: trailing partial frame of {info.tail_bytes} bytes dropped "
            f"({info.total_bytes} bytes = {info.num_frames} frames of bytes_per_frame={info.bytes_per_frame} "
            f"+ {info.tail_bytes})",
            RadteachWarning,
            stacklevel=2,
        )
    stop = info.num_frames if max_frames is None else min(info.num_frames, start_frame + max_frames)
    return _iter_frames(info, cfg, order, chunk_frames, start_frame, stop)


def _iter_frames(
    info: CaptureInfo, cfg: RadarConfig, order: str, chunk_frames: int, start: int, stop: int
) -> Iterator[np.ndarray]:
    stream = _Stream(info.files, info.file_bytes)
    bpf = info.bytes_per_frame
    try:
        for f0 in range(start, stop, chunk_frames):
            n = min(chunk_frames, stop - f0)
            raw = stream.read(f0 * bpf, n * bpf).view("<i2")
            yield decode_lvds(raw, order=order).reshape((n, *cfg.cube_shape))
    finally:
        stream.close()


# ---------------------------------------------------------------------- writing


def write_frames(path: PathLike, cube: np.ndarray, *, order: str, mode: str = "wb") -> int:
    """Write complex ADC frames as a raw capture (int16 LE in the given LVDS order).

    Args:
        path: output .bin file.
        cube: complex ``[frames, loops, tx, rx, samples]`` (or one frame ``[loops, tx, rx, samples]``)
            in ADC counts; rounded to the nearest integer (half to even) and clipped to int16.
        order: LVDS sample order (`LVDS_ORDERS`).
        mode: ``"wb"`` (create or truncate) or ``"ab"`` (append frames to an existing capture).

    Returns:
        the number of bytes written.
    """
    order = _check_order(order)
    if mode not in ("wb", "ab"):
        raise ConfigError(f"write_frames: mode is {mode!r}, expected 'wb' or 'ab'")
    cube = np.asarray(cube)
    if not np.iscomplexobj(cube):
        raise DataFormatError(f"write_frames: cube has dtype {cube.dtype}, expected complex samples")
    if cube.ndim == 4:
        cube = cube[np.newaxis]
    if cube.ndim != 5:
        raise DataFormatError(
            f"write_frames: cube has shape {list(cube.shape)}, expected [frames, loops, tx, rx, samples]"
        )
    frame_size = int(np.prod(cube.shape[1:]))
    if order != "IQIQ" and frame_size % 2:
        raise DataFormatError(
            f"write_frames: a frame holds {frame_size} samples (odd), expected an even number for "
            f"LVDS order {order}"
        )
    step = max(1, _WRITE_CHUNK_SAMPLES // max(frame_size, 1))
    written = 0
    try:
        with open(path, mode) as f:
            for f0 in range(0, cube.shape[0], step):
                data = encode_lvds(cube[f0 : f0 + step], order=order)
                f.write(data.tobytes())  # (numpy's tofile reports a full disk without its errno)
                written += data.nbytes
    except OSError as exc:  # name the file (a full disk's error does not)
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
    return written


# ---------------------------------------------------------------------- UDP recordings


@dataclass(frozen=True)
class UdpReassembly:
    """The byte stream rebuilt from a DCA1000 UDP recording.

    Attributes:
        data: uint8 ``[total_bytes]``, the raw ADC byte stream (read-only memmap of ``path`` when an
            output file was written, else in memory).
        path: the output .bin file, or None.
        payload_size: payload bytes per packet (all but the final packet of the stream).
        num_packets: packets in the recording, duplicates included.
        lost_packets: packets missing from the byte count sequence (their bytes are zero).
        lost_bytes: bytes zero-filled.
        duplicate_packets: packets whose byte count had already been seen.
        out_of_order_packets: packets arriving after a packet with a larger byte count.
        total_bytes: length of the stream.
    """

    data: np.ndarray
    path: Path | None
    payload_size: int
    num_packets: int
    lost_packets: int
    lost_bytes: int
    duplicate_packets: int
    out_of_order_packets: int
    total_bytes: int


def _header_values(headers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sequence numbers and byte counts (int64) of uint8 headers ``[k, 10]``."""
    h = headers.astype(np.int64)
    seq = (h[:, :4] << np.array([0, 8, 16, 24], dtype=np.int64)).sum(axis=1)
    count = (h[:, 4:10] << np.array([0, 8, 16, 24, 32, 40], dtype=np.int64)).sum(axis=1)
    return seq, count


def _consistent(seq: np.ndarray, count: np.ndarray, seq0: int, count0: int, payload: int) -> np.ndarray:
    """Whether each header fits the first: byte count advances by ``payload`` per sequence number."""
    return count - count0 == (seq - seq0) * payload


def _infer_payload_size(buf: np.ndarray, where: str) -> int:
    """Payload size P such that the packet headers at offsets k·(10 + P) are consistent."""
    size = buf.size
    seq0, count0 = (int(v[0]) for v in _header_values(np.asarray(buf[:_UDP_HEADER])[np.newaxis]))
    max_p = min(size - 2 * _UDP_HEADER, _UDP_MAX_PAYLOAD)
    if max_p >= 1:
        # Row j is the would-be header of the second packet if P = j + 1.
        window = np.lib.stride_tricks.sliding_window_view(
            np.asarray(buf[_UDP_HEADER + 1 : 2 * _UDP_HEADER + max_p]), _UDP_HEADER
        )
        seq, count = _header_values(window)
        candidates = np.arange(1, max_p + 1)
        hits = candidates[_consistent(seq, count, seq0, count0, candidates)]
        for p in hits.tolist():
            k = min((size - _UDP_HEADER) // (_UDP_HEADER + p) + 1, 9)
            offsets = np.arange(k) * (_UDP_HEADER + p)
            headers = np.asarray(buf)[offsets[:, None] + np.arange(_UDP_HEADER)]
            s, c = _header_values(headers)
            # The next few headers must agree too, and not all be copies of the first (zero payloads).
            if _consistent(s, c, seq0, count0, p).all() and (s != seq0).any():
                return int(p)
    if count0 % (size - _UDP_HEADER) == 0:
        return size - _UDP_HEADER  # a single packet
    raise DataFormatError(
        f"{where}: no payload size P makes the headers at byte 0 (sequence {seq0}, byte count {count0}) "
        "and byte 10+P consistent, expected DCA1000 UDP packets (4-byte LE sequence number, "
        "6-byte LE byte count, payload) of one payload size"
    )


def reassemble_udp(
    path_or_bytes: PathLike | bytes | bytearray | memoryview, *, out_path: PathLike | None = None
) -> UdpReassembly:
    """Rebuild the raw ADC byte stream from a recording of DCA1000 UDP data packets.

    Every packet but the recording's last has the same payload size P, inferred from the headers.
    Payloads are placed at their byte count, so reordered and duplicated packets are harmless; the
    bytes of lost packets (gaps in the byte count, including before the first received packet) are
    zero-filled and reported in one `RadteachWarning`. An incomplete trailing header is dropped with a
    warning.

    Args:
        path_or_bytes: the recording file, or its bytes.
        out_path: write the stream to this .bin file (memory-mapped, for large recordings); None keeps
            it in memory.

    Returns:
        `UdpReassembly` with the stream and the packet statistics.
    """
    if isinstance(path_or_bytes, (bytes, bytearray, memoryview)):
        where = "<udp bytes>"
        buf = np.frombuffer(path_or_bytes, dtype=np.uint8)
    else:
        src = Path(path_or_bytes)
        where = str(src)
        if not src.is_file():
            raise DataFormatError(f"{src}: file not found, expected a DCA1000 UDP packet recording")
        size = src.stat().st_size
        buf = np.memmap(src, dtype=np.uint8, mode="r") if size else np.zeros(0, np.uint8)
    if buf.size <= _UDP_HEADER:
        raise DataFormatError(
            f"{where}: {buf.size} bytes, expected at least one UDP packet (10-byte header and payload)"
        )

    p = _infer_payload_size(buf, where)
    packet = _UDP_HEADER + p
    full = buf.size // packet
    rest = buf.size - full * packet
    if 0 < rest <= _UDP_HEADER:
        warnings.warn(
            f"{where}: byte {full * packet}: trailing {rest} bytes (an incomplete packet header) dropped",
            RadteachWarning,
            stacklevel=2,
        )
    short = rest - _UDP_HEADER if rest > _UDP_HEADER else 0

    packets = buf[: full * packet].reshape(full, packet)
    headers = np.asarray(packets[:, :_UDP_HEADER])
    if short:
        headers = np.concatenate(
            [headers, np.asarray(buf[full * packet : full * packet + _UDP_HEADER])[None]]
        )
    seq, count = _header_values(headers)
    lengths = np.full(seq.size, p, dtype=np.int64)
    if short:
        lengths[-1] = short
    ok = _consistent(seq, count, int(seq[0]), int(count[0]), p) & (count % p == 0)
    if not ok.all():
        k = int(np.argmin(ok))
        raise DataFormatError(
            f"{where}: byte {k * packet}: packet header has sequence {int(seq[k])} and byte count "
            f"{int(count[k])}, expected byte count {int(count[0]) + (int(seq[k]) - int(seq[0])) * p} "
            f"(a multiple of the payload size {p} inferred from the first packets)"
        )

    slots = count // p
    total = int((count + lengths).max())
    unique_slots, first = np.unique(slots, return_index=True)
    covered = int(lengths[first].sum())
    lost_bytes = total - covered
    lost_packets = -(-total // p) - unique_slots.size
    duplicates = seq.size - unique_slots.size
    running_max = np.maximum.accumulate(count)
    out_of_order = int((count[1:] < running_max[:-1]).sum())

    if out_path is None:
        out: np.ndarray = np.zeros(total, dtype=np.uint8)
    else:
        with open(out_path, "wb") as f:
            f.truncate(total)
        out = np.memmap(out_path, dtype=np.uint8, mode="r+", shape=(total,))
    rows = out[: (total // p) * p].reshape(-1, p)
    step = max(1, (8 << 20) // packet)
    full_slots = slots[:full]
    for k0 in range(0, full, step):
        rows[full_slots[k0 : k0 + step]] = packets[k0 : k0 + step, _UDP_HEADER:]
    if short:
        start = int(count[-1])
        out[start : start + short] = buf[full * packet + _UDP_HEADER :]

    if lost_packets or lost_bytes:
        warnings.warn(
            f"{where}: {lost_packets} packets lost ({lost_bytes} bytes zero-filled) of "
            f"{-(-total // p)} in the stream, payload size {p} bytes",
            RadteachWarning,
            stacklevel=2,
        )
    if out_path is not None:
        out.flush()
        del rows, out
        out = np.memmap(out_path, dtype=np.uint8, mode="r", shape=(total,))
    return UdpReassembly(
        data=out,
        path=None if out_path is None else Path(out_path),
        payload_size=p,
        num_packets=int(seq.size),
        lost_packets=int(lost_packets),
        lost_bytes=int(lost_bytes),
        duplicate_packets=int(duplicates),
        out_of_order_packets=out_of_order,
        total_bytes=total,
    )


def read_udp_frames(
    path: PathLike,
    cfg: RadarConfig,
    *,
    order: str | None = None,
    chunk_frames: int = 16,
    start_frame: int = 0,
    max_frames: int | None = None,
    out_path: PathLike | None = None,
) -> Iterator[np.ndarray]:
    """Reassemble a DCA1000 UDP recording (`reassemble_udp`) and read its frames like `read_frames`.

    The stream is written to ``out_path`` (kept) or to a temporary file (removed when the iterator is
    exhausted, closed or garbage-collected). Yields complex64 ``[n, loops, tx, rx, samples]``.
    """
    order = _check_cfg(cfg, order)
    tmp = None
    if out_path is None:
        tmp = tempfile.TemporaryDirectory(prefix="radteach-udp-")
        out_path = Path(tmp.name) / "stream.bin"
    try:
        reassemble_udp(path, out_path=out_path)
        frames = read_frames(
            out_path,
            cfg,
            order=order,
            chunk_frames=chunk_frames,
            start_frame=start_frame,
            max_frames=max_frames,
        )
    except BaseException:
        if tmp is not None:
            tmp.cleanup()
        raise
    return _iter_and_cleanup(frames, tmp)


def _iter_and_cleanup(
    frames: Iterator[np.ndarray], tmp: tempfile.TemporaryDirectory | None
) -> Iterator[np.ndarray]:
    try:
        yield from frames
    finally:
        close = getattr(frames, "close", None)
        if close is not None:
            close()
        if tmp is not None:
            tmp.cleanup()
