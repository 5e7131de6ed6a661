#!/usr/bin/env python3
"""Draws the project's warehouse map, data/maps/warehouse.{pgm,yaml}.

Deterministic (no randomness, Python standard library only); the output is
committed, rerun with `python3 scripts/make_warehouse_map.py [out_dir]`.

ROS map_server format: P5 PGM, occupied = 0 (black), free = 254 (white),
unknown = 205; YAML with mode trinary, resolution 0.05 m, origin [0, 0, 0].
The image stores the top row (largest y) first.

Layout (world frame, metres; x right/east, y up/north; the map is 24 x 16 m,
480 x 320 cells; every coordinate below is a multiple of 0.05):

  Outer walls        0.2 m thick: free interior x in [0.2, 23.8], y in [0.2, 15.8].
  Open area          y in [0.2, 5.0], full width (a loading/staging area with
                     boxes, see below).
  Shelving rows      four rows running along x, each in two segments split by
                     the cross aisle: left x in [2.2, 10.8], right x in [13.2, 21.8].
                       R1  y in [5.0, 6.0]
                       R2  y in [8.2, 9.2]
                       R3  y in [11.4, 12.4]
                       R4  y in [14.8, 15.8]   (against the north wall)
  Aisles (along x)   A1  y in [6.0, 8.2]    2.2 m wide, centre line y = 7.1
                     A2  y in [9.2, 11.4]   2.2 m wide, centre line y = 10.3
                     A3  y in [12.4, 14.8]  2.4 m wide, centre line y = 13.6
  Cross aisle        x in [10.8, 13.2]  2.4 m wide, centre line x = 12.0,
                     from the open area (y = 5.0) to the north shelf R4.
  End aisles         west x in [0.2, 2.2] (centre x = 1.2),
                     east x in [21.8, 23.8] (centre x = 22.8).
  Boxes (obstacles near the likely routes; x0 x1 y0 y1):
                       B1  [5.0, 5.8] x [2.2, 3.0]     open area, west
                       B2  [8.4, 9.0] x [3.6, 4.2]     open area, near R1
                       B3  [15.0, 15.8] x [1.4, 2.2]   open area, east
                       B4  [6.6, 7.2] x [6.0, 6.6]     in A1, against R1
                                                       (narrows A1 to 1.6 m)
                       B5  [17.0, 17.6] x [10.8, 11.4] in A2, against R3
                       B6  [10.8, 11.3] x [9.6, 10.1]  at the A2/cross-aisle
                                                       junction, west side
  Unknown            none (the whole interior is mapped).

Good start/goal poses for scenarios: the open area (e.g. (2, 2.5) to (22, 2.5)),
aisle centre lines (y = 7.1, 10.3, 13.6) between x = 2.5 and 21.5, the cross
aisle (x = 12.0) and the end aisles (x = 1.2, 22.8).
"""

import os
import sys

RESOLUTION = 0.05
WIDTH_M, HEIGHT_M = 24.0, 16.0
FREE, OCCUPIED = 254, 0

WALL = 0.2
SEGMENTS_X = [(2.2, 10.8), (13.2, 21.8)]
ROWS_Y = [(5.0, 6.0), (8.2, 9.2), (11.4, 12.4), (14.8, 15.8)]
BOXES = [
    (5.0, 5.8, 2.2, 3.0),
    (8.4, 9.0, 3.6, 4.2),
    (15.0, 15.8, 1.4, 2.2),
    (6.6, 7.2, 6.0, 6.6),
    (17.0, 17.6, 10.8, 11.4),
    (10.8, 11.3, 9.6, 10.1),
]


def cells(v):
    """Metres -> whole cells (every coordinate is a multiple of the resolution)."""
    n = round(v / RESOLUTION)
    assert abs(n * RESOLUTION - v) < 1e-9, v
    return n


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "data", "maps")
    w, h = cells(WIDTH_M), cells(HEIGHT_M)
    # grid[row][col], row 0 = bottom (y = 0), as dynojepp::OccupancyGrid.
    grid = [[FREE] * w for _ in range(h)]

    def fill(x0, x1, y0, y1):
        for r in range(cells(y0), cells(y1)):
            for c in range(cells(x0), cells(x1)):
                grid[r][c] = OCCUPIED

    fill(0.0, WIDTH_M, 0.0, WALL)
    fill(0.0, WIDTH_M, HEIGHT_M - WALL, HEIGHT_M)
    fill(0.0, WALL, 0.0, HEIGHT_M)
    fill(WIDTH_M - WALL, WIDTH_M, 0.0, HEIGHT_M)
    for y0, y1 in ROWS_Y:
        for x0, x1 in SEGMENTS_X:
            fill(x0, x1, y0, y1)
    for box in BOXES:
        fill(*box)

    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "warehouse.pgm"), "wb") as f:
        f.write(b"P5\n")
        f.write(b"%d %d\n255\n" % (w, h))
        for r in reversed(range(h)):  # top row first
            f.write(bytes(grid[r]))
    with open(os.path.join(out_dir, "warehouse.yaml"), "w") as f:
        f.write("# dynojepp warehouse map (scripts/make_warehouse_map.py); "
                "layout in that script's header.\n")
        f.write("image: warehouse.pgm\n")
        f.write("mode: trinary\n")
        f.write("resolution: 0.05\n")
        f.write("origin: [0.0, 0.0, 0.0]\n")
        f.write("negate: 0\n")
        f.write("occupied_thresh: 0.65\n")
        f.write("free_thresh: 0.25\n")


if __name__ == "__main__":
    main()
