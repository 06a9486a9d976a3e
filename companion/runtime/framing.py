"""MAVLink frames out of a byte stream, without decoding them.  Pure (no I/O).

The companion needs a dozen of the messages an autopilot streams; the rest (VFR_HUD,
BATTERY_STATUS, RAW_IMU, VIBRATION... the real firmware streams dozens) it only passes on
to the ground station and the .tlog, as they came.  pymavlink's parser decodes every frame
into a message object, which is most of a tick's link cost.  ``FrameSplitter`` instead cuts
the bytes into frames by their headers, checks each frame's CRC (CRC-16/MCRF4XX over the
header and payload plus the message's CRC_EXTRA, in C through ``binascii``), and hands back
the raw bytes with the message id; the link decodes only the ids it wants (``decode``:
pymavlink's message objects, built without re-checking what the splitter checked) and keeps
the others as ``RawFrame``, which the router and the .tlog use unchanged.

Framing (mavlink.io, "Packet Serialization"): MAVLink 1: 0xFE, len, seq, sysid, compid,
msgid (1 byte), payload, CRC (2); MAVLink 2: 0xFD, len, incompat_flags, compat_flags, seq,
sysid, compid, msgid (3 bytes, little-endian), payload, CRC (2), then a 13-byte signature
when incompat_flags bit 0 is set.  A MAVLink 2 frame with any other incompat flag is dropped
(the spec: a receiver must drop what it does not understand), as pymavlink does.

Robustness, as pymavlink's ``robust_parsing``: bytes before a start marker are skipped; a
frame whose CRC fails is dropped and the search restarts one byte after its marker (a marker
value inside garbage must not swallow the real frame behind it); an incomplete frame stays
in the buffer until the next read completes it.  A message id the dialect does not know has
no CRC_EXTRA to check against: it is passed on whole, as pymavlink passes its
``MAVLink_unknown``, when the next frame's start marker follows it (or the read ends there).
"""
from __future__ import annotations

import binascii
import operator
import re
import struct

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

MAGIC_V1, MAGIC_V2 = 0xFE, 0xFD
HEADER_V1, HEADER_V2 = 6, 10
SIGNATURE_LEN = 13
IFLAG_SIGNED = 0x01
CRC_LEN = 2

# the dialect: id -> (name, CRC_EXTRA); pymavlink's own table
_MESSAGES = {i: (c.msgname, bytes((c.crc_extra,))) for i, c in mavlink2.mavlink_map.items()}
_BIT_REVERSED = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc_mcrf4xx(data: bytes, crc: int = 0xFFFF) -> int:
    """MAVLink's checksum (CRC-16/MCRF4XX: poly 0x1021 reflected, init 0xFFFF), in C.

    ``binascii.crc_hqx`` is the same polynomial unreflected; a reflected CRC equals the
    unreflected one over bit-reversed bytes, bit-reversed (the init 0xFFFF is its own mirror)."""
    r = _BIT_REVERSED
    c = binascii.crc_hqx(data.translate(r), (r[crc & 0xFF] << 8) | r[crc >> 8])
    return (r[c & 0xFF] << 8) | r[c >> 8]


def _target_offsets(cls) -> dict[str, int]:
    """Payload byte offsets of target_system / target_component (wire order: pymavlink's
    ``ordered_fieldnames``, one struct token each)."""
    tokens = re.findall(r"\d*[a-zA-Z?]", cls.unpacker.format.lstrip("<>=!@"))
    out, offset = {}, 0
    for name, token in zip(cls.ordered_fieldnames, tokens):
        if name in ("target_system", "target_component"):
            out[name] = offset
        offset += struct.calcsize("<" + token)
    return out


_TARGETS = {i: _target_offsets(c) for i, c in mavlink2.mavlink_map.items()
            if "target_system" in c.fieldnames or "target_component" in c.fieldnames}


class RawFrame:
    """A frame passed on undecoded: its bytes, as received, and what the header says.  It
    answers what a router asks of a pymavlink message (type, source, sequence, targets, the
    bytes), so the ground-station path takes either."""

    __slots__ = ("buf", "msgid", "src_system", "src_component", "seq", "header_len", "payload_len")

    def __init__(self, buf: bytes, msgid: int, src_system: int, src_component: int, seq: int,
                 header_len: int, payload_len: int):
        self.buf, self.msgid, self.src_system, self.src_component, self.seq = buf, msgid, src_system, src_component, seq
        self.header_len, self.payload_len = header_len, payload_len

    def get_type(self) -> str:
        known = _MESSAGES.get(self.msgid)
        return known[0] if known is not None else f"UNKNOWN_{self.msgid}"

    def get_msgId(self) -> int:  # noqa: N802 (pymavlink's name)
        return self.msgid

    def get_srcSystem(self) -> int:  # noqa: N802
        return self.src_system

    def get_srcComponent(self) -> int:  # noqa: N802
        return self.src_component

    def get_seq(self) -> int:
        return self.seq

    def get_msgbuf(self) -> bytes:
        return self.buf

    def __getattr__(self, name: str):
        # the routing fields only, read from the payload (a MAVLink 2 payload may be cut after
        # its last non-zero byte: a field past the end is 0)
        if name in ("target_system", "target_component"):
            offset = _TARGETS.get(self.msgid, {}).get(name)
            if offset is not None:
                return self.buf[self.header_len + offset] if offset < self.payload_len else 0
        raise AttributeError(name)

    def __repr__(self) -> str:
        return f"RawFrame({self.get_type()} from {self.src_system}/{self.src_component}, {len(self.buf)} bytes)"


class _Layout:
    """How one message's payload becomes its constructor's arguments, worked out once from
    pymavlink's class (what ``MAVLink.decode`` works out on every call): the wire-order fields
    put back in declaration order (``orders``) and the char arrays (``Ns`` tokens) to cut at
    their first NUL."""

    __slots__ = ("cls", "unpack_from", "size", "reorder", "strings")

    def __init__(self, cls):
        self.cls, self.unpack_from, self.size = cls, cls.unpacker.unpack_from, cls.unpacker.size
        tokens = re.findall(r"\d*[a-zA-Z?]", cls.unpacker.format.lstrip("<>=!@"))
        orders = list(cls.orders)
        getter = operator.itemgetter(*orders)
        self.reorder = getter if len(orders) > 1 else (lambda t, g=getter: (g(t),))
        self.strings = tuple(i for i, k in enumerate(orders) if tokens[k].endswith("s"))


def _layout(cls) -> _Layout | None:
    """None for a message with numeric arrays (pymavlink groups their elements into lists:
    those few go through its own decoder)."""
    return _Layout(cls) if all(n == 1 for n in cls.lengths) else None


_LAYOUTS = {i: _layout(c) for i, c in mavlink2.mavlink_map.items()}
_HEADER = mavlink2.MAVLink_header


def decode(mav, frame: RawFrame):
    """``mav.decode(bytearray(frame.buf))`` for a frame the splitter has cut and CRC-checked, on
    a link without a signing key: the same message object (its fields, ``_header``, ``_msgbuf``,
    ``_payload``, ``_crc``, and the signing counter pymavlink keeps), without pymavlink's generic
    walk that checks the length and the CRC again, slices the buffer four times and reorders the
    fields in a Python loop (most of a tick's decoding cost).  A link with a key, an unknown id
    and a message with arrays go through ``mav.decode`` itself."""
    layout = _LAYOUTS.get(frame.msgid)
    if layout is None or mav.signing.secret_key is not None:
        return mav.decode(bytearray(frame.buf))
    buf, hlen, plen = frame.buf, frame.header_len, frame.payload_len
    signed = hlen == HEADER_V2 and buf[2] & IFLAG_SIGNED
    if signed:
        mav.signing.sig_count += 1
    # MAVLink 2 cuts the payload's trailing zeros (and a sender with an older dialect sends fewer
    # extension fields, a newer one more): padded with zeros, read to the length this dialect knows
    payload = buf[hlen:hlen + plen]
    if plen < layout.size:
        payload += bytes(layout.size - plen)
    fields = layout.reorder(layout.unpack_from(payload))
    if layout.strings:
        fields = list(fields)
        for i in layout.strings:
            fields[i] = fields[i].rstrip(b"\x00")
    try:
        m = layout.cls(*fields)
    except Exception as exc:
        raise mavlink2.MAVError(f"Unable to instantiate MAVLink message of type {layout.cls} : {exc}") from exc
    msgbuf = bytearray(buf)
    tail = CRC_LEN + (SIGNATURE_LEN if signed else 0)
    m._signed = False
    m._msgbuf = msgbuf
    m._payload = msgbuf[6:-tail]   # sic: pymavlink's offset, for MAVLink 1 and 2 alike
    m._crc = buf[hlen + plen] | (buf[hlen + plen + 1] << 8)
    if hlen == HEADER_V2:
        m._header = _HEADER(frame.msgid, buf[2], buf[3], plen, frame.seq, frame.src_system, frame.src_component)
    else:
        m._header = _HEADER(frame.msgid, 0, 0, plen, frame.seq, frame.src_system, frame.src_component)
    return m


WIRE_V2 = float(mavlink2.WIRE_PROTOCOL_VERSION) == 2.0   # the dialect's, fixed at import
_HEADER_V2 = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")


class FastPack:
    """``pack`` for a pymavlink message class sent many times a second (the RC override on every
    tick, the companion's heartbeat): a plain MAVLink 2 frame from a prebuilt struct and the C
    checksum, where pymavlink's ``_pack`` builds a header object, byte arrays and a CRC object
    for every frame.  The bytes are pymavlink's (tested); a signed link (or MAVLink 1) goes
    through pymavlink's own pack, which signs.  ``MAVLink.send`` still numbers and counts the
    frame, and the link's .tlog copy reads ``get_msgbuf()`` as for any message.  A mixin ahead of
    the pymavlink class, for messages without arrays (their fields go on the wire in
    ``ordered_fieldnames`` order); each class gets its own ``pack`` with its constants bound."""

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if not all(n == 1 for n in cls.lengths) or len(cls.ordered_fieldnames) < 2:
            raise TypeError(f"{cls.__name__}: FastPack packs messages of two or more plain fields")
        pymavlink_pack, fields, pack_payload = cls.pack, operator.attrgetter(*cls.ordered_fieldnames), cls.unpacker.pack
        id_low, id_high, crc_extra = cls.id & 0xFFFF, cls.id >> 16, bytes((cls.crc_extra,))

        def pack(self, mav, force_mavlink1: bool = False) -> bytes:
            if force_mavlink1 or mav.signing.sign_outgoing or not WIRE_V2:
                return pymavlink_pack(self, mav, force_mavlink1)
            payload = pack_payload(*fields(self))
            payload = payload.rstrip(b"\0") or payload[:1]   # MAVLink 2 drops trailing zeros (at least 1 byte stays)
            frame = _HEADER_V2.pack(MAGIC_V2, len(payload), 0, 0, mav.seq, mav.srcSystem, mav.srcComponent,
                                    id_low, id_high) + payload
            crc = crc_mcrf4xx(frame[1:] + crc_extra)   # header and payload, then CRC_EXTRA
            frame += _CRC.pack(crc)
            self._payload, self._crc, self._msgbuf = payload, crc, bytearray(frame)
            return frame
        cls.pack = pack


class FrameSplitter:
    """Bytes in, whole CRC-checked frames out: ``split(data)`` returns the frames completed by
    ``data`` as ``RawFrame`` (in order) and keeps an incomplete tail for the next call."""

    def __init__(self):
        self._buf = b""
        self.bad_crc = 0          # frames dropped for their checksum
        self.bad_flags = 0        # MAVLink 2 frames with incompat flags we do not know
        self.skipped_bytes = 0    # garbage between frames

    def split(self, data: bytes) -> list[RawFrame]:
        buf = self._buf + data if self._buf else bytes(data)
        out: list[RawFrame] = []
        i, n = 0, len(buf)
        find = buf.find
        while i < n:
            c = buf[i]
            if c != MAGIC_V2 and c != MAGIC_V1:
                # the next start marker of either version
                j2, j1 = find(b"\xfd", i), find(b"\xfe", i)
                j = min(j for j in (j1, j2, n) if j >= 0)
                self.skipped_bytes += j - i
                i = j
                continue
            if c == MAGIC_V2:
                if n - i < HEADER_V2:
                    break
                plen, iflags = buf[i + 1], buf[i + 2]
                total = HEADER_V2 + plen + CRC_LEN + (SIGNATURE_LEN if iflags & IFLAG_SIGNED else 0)
                if n - i < total:
                    break
                msgid = buf[i + 7] | (buf[i + 8] << 8) | (buf[i + 9] << 16)
                hlen, seq, sysid, compid = HEADER_V2, buf[i + 4], buf[i + 5], buf[i + 6]
                if iflags & ~IFLAG_SIGNED:
                    self.bad_flags += 1
                    i += 1
                    continue
            else:
                if n - i < HEADER_V1:
                    break
                plen = buf[i + 1]
                total = HEADER_V1 + plen + CRC_LEN
                if n - i < total:
                    break
                msgid, hlen, seq, sysid, compid = buf[i + 5], HEADER_V1, buf[i + 2], buf[i + 3], buf[i + 4]
            known = _MESSAGES.get(msgid)
            if known is not None:
                end = i + hlen + plen
                crc = crc_mcrf4xx(buf[i + 1:end] + known[1])   # header and payload, then CRC_EXTRA
                if crc != buf[end] | (buf[end + 1] << 8):
                    self.bad_crc += 1
                    i += 1            # resynchronise just after this false or damaged start
                    continue
            elif i + total < n and buf[i + total] not in (MAGIC_V1, MAGIC_V2):
                # an id the dialect does not know cannot be checked: believed only where the next
                # frame starts right behind it (a start marker in garbage would swallow real frames)
                self.skipped_bytes += 1
                i += 1
                continue
            out.append(RawFrame(buf[i:i + total], msgid, sysid, compid, seq, hlen, plen))
            i += total
        self._buf = buf[i:]   # at most one frame's length: the loop stops only before an incomplete one
        return out

    def reset(self) -> None:
        self._buf = b""
