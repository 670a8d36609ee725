"""Gymnasium 1.4.0 CarRacing-v3 tracks, for `tests/carracing_track.rs`.

Usage: carracing_tracks.py SEED [SEED ...]

For each seed, `reset(seed=SEED)` on the unwrapped env, then one JSON line:
{"seed", "attempts" (calls of `_create_track`), "tiles" (`len(track)`),
"points": [[alpha, beta, x, y], ...], "polys": [[[x, y] x 4], [r, g, b]], ...]}
with every float as `float.hex()` so the comparison is bit-exact.

The colours are those `_create_track` gives: they are copied before
`reset`'s first `step`, where the car's contacts reset the tiles it touches
to `road_color`.
"""

import json
import sys

import gymnasium


def hexes(values):
    return [float(v).hex() for v in values]


def main():
    env = gymnasium.make("CarRacing-v3").unwrapped
    create = env._create_track
    calls = [0]
    colors = []

    def counted():
        calls[0] += 1
        ok = create()
        colors[:] = [[float(c) for c in color] for _, color in env.road_poly]
        return ok

    env._create_track = counted
    for arg in sys.argv[1:]:
        calls[0] = 0
        env.reset(seed=int(arg))
        print(json.dumps({
            "seed": int(arg),
            "attempts": calls[0],
            "tiles": len(env.track),
            "points": [hexes(p) for p in env.track],
            "polys": [[[hexes(v) for v in verts], hexes(color)]
                      for (verts, _), color in zip(env.road_poly, colors)],
        }))
    env.close()


if __name__ == "__main__":
    main()
