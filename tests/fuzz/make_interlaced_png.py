# Writes a 5x4 8-bit RGB Adam7-interlaced PNG (no encoder at hand writes one).
import struct, sys, zlib
w, h = 5, 4
px = lambda x, y: bytes(((x * 50) & 255, (y * 60) & 255, (x * y * 20) & 255))
passes = [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)]
raw = b""
for x0, y0, dx, dy in passes:
    for y in range(y0, h, dy):
        row = b"".join(px(x, y) for x in range(x0, w, dx))
        if row:
            raw += b"\0" + row
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 1)) + \
      chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
open(sys.argv[1], "wb").write(png)
