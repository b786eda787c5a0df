#!/usr/bin/env python3
"""Independent reference encoder for docs/protocol.md's examples.

Written from the spec alone (struct + zlib.crc32 + a textbook COBS), not from
the Rust code, so `tests/wire.rs` pins the Rust encoder to a second
implementation. Run: python3 crates/protocol/tests/gen_examples.py
"""
import struct, zlib

def cobs(data: bytes) -> bytes:
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block; block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block; block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out)

def frame(seq, ty, payload=b""):
    raw = bytes([1, seq, ty, len(payload)]) + payload
    raw += struct.pack("<I", zlib.crc32(raw))
    return cobs(raw) + b"\x00"

f32 = lambda v: struct.pack("<f", v)
axis_cfg = struct.pack("<B", 2) + f32(50.0) + f32(200.0) + f32(1.0) + f32(0.0) + f32(60000.0) \
    + struct.pack("<HiiIII", 2048, -1300000, 1300000, 500000, 200, 2000)
seg = struct.pack("<IIBB", 4000, 2000, 0, 2) + struct.pack("<ii", 1000, 250000) + struct.pack("<ii", -500, -125000)
seg_end = struct.pack("<IIBB", 6000, 2000, 1, 1) + struct.pack("<ii", 1500, 0)
telem = struct.pack("<IIBBBHIHIIBB", 123456, 4200, 1, 0, 0xFF, 1000, 200000, 100, 150, 50, 1, 2) \
    + struct.pack("<iiiH", 1000, 1003, 3, 2100) + struct.pack("<iiiH", -20, -22, -2, 2040)
examples = [
    ("identify", 0, 0x01, b""),
    ("heartbeat", 7, 0x02, b""),
    ("configure", 1, 0x03, struct.pack("<BHHH", 6, 100, 200, 50)),
    ("configure_axis", 2, 0x04, axis_cfg),
    ("segment", 3, 0x05, seg),
    ("segment_end", 4, 0x05, seg_end),
    ("start", 5, 0x06, b""),
    ("feed_hold", 6, 0x07, b""),
    ("resume", 8, 0x08, b""),
    ("feed_override", 9, 0x09, struct.pack("<H", 500)),
    ("abort", 10, 0x0A, b""),
    ("estop", 11, 0x0B, b""),
    ("clear_fault", 12, 0x0C, b""),
    ("set_param", 13, 0x0D, struct.pack("<BBf", 1, 0, 80.0)),
    ("set_position", 14, 0x0E, struct.pack("<Bii", 2, 0, -864200)),
    ("ack", 4, 0x81, b""),
    ("nak", 4, 0x82, b""),
    ("identity", 1, 0x83, struct.pack("<BBIIH", 1, 6, 1000000, 200, 128)),
    ("telemetry", 5, 0x84, telem),
    ("rejected", 6, 0x85, struct.pack("<BB", 5, 3)),
]
for name, seq, ty, payload in examples:
    print(f"{name:16} {frame(seq, ty, payload).hex(' ')}")
