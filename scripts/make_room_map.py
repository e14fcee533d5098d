#!/usr/bin/env python3
"""Writes a ROS map_server map of a 6 m x 4 m room (PNG, trinary, 2 cm cells) for the demo.

Walls 10 cm thick with a door, a table, a pillar, and a strip beyond the east wall that the
robot never saw (unknown, grey 205), as a SLAM map would have it.
Usage: make_room_map.py OUT_DIR   (writes OUT_DIR/room.png and OUT_DIR/room.yaml)
"""
import math
import pathlib
import struct
import sys
import zlib

RESOLUTION = 0.02  # metres per cell
ORIGIN = (-0.5, -0.5)  # world position of the image's lower-left corner
WIDTH, HEIGHT = 350, 250  # cells: 7 m x 5 m, the room and a margin
FREE, OCCUPIED, UNKNOWN = 254, 0, 205


def shade(x, y):
    """The map_server pixel for the world point (x, y), in metres."""
    if x > 6.2:
        return UNKNOWN
    in_room = 0.0 <= x <= 6.0 and 0.0 <= y <= 4.0
    wall = in_room and (x < 0.1 or x > 5.9 or y < 0.1 or y > 3.9)
    door = x < 0.1 and 1.5 <= y <= 2.4
    table = 3.6 <= x <= 4.6 and 0.8 <= y <= 1.4
    pillar = math.hypot(x - 1.0, y - 3.0) <= 0.15
    if (wall and not door) or table or pillar:
        return OCCUPIED
    return FREE if in_room else UNKNOWN


def png_grey8(width, height, rows):
    """A greyscale 8-bit PNG; rows top to bottom."""

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    raw = b"".join(b"\x00" + bytes(row) for row in rows)
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for row in range(HEIGHT):  # the image's top row is the map's highest y
        y = ORIGIN[1] + (HEIGHT - 1 - row + 0.5) * RESOLUTION
        rows.append([shade(ORIGIN[0] + (col + 0.5) * RESOLUTION, y) for col in range(WIDTH)])
    (out / "room.png").write_bytes(png_grey8(WIDTH, HEIGHT, rows))
    (out / "room.yaml").write_text(
        "image: room.png\n"
        f"resolution: {RESOLUTION}\n"
        f"origin: [{ORIGIN[0]}, {ORIGIN[1]}, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
        "mode: trinary\n")


if __name__ == "__main__":
    main()
