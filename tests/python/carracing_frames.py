"""Gymnasium 1.4.0 CarRacing-v3 frames and the scenes behind them, for
`tests/carracing_render.rs`.

Usage: carracing_frames.py SEED:POLICY [SEED:POLICY ...]

For each pair: continuous CarRacing-v3 (the unwrapped env), `reset(seed=SEED)`,
then the fixed actions of `POLICIES[POLICY]`: "drive" (gas along the road,
then alternating steering with gas or braking, off the road and back: wheel
stripes, kerbs, grass, every HUD bar) or "idle" (standing still for 100
steps, so the reward text goes negative, then gas and steering onto the
grass). At each step of `STEPS` (0 is the frame `reset` returns), one JSON
line with everything `hirl::env::car_racing::render::Scene` needs and the
observation itself:

{"seed", "policy", "step",
 "hull": {"x", "y", "s", "c", "angle"}   (hull.transform.position, .q.s/.q.c,
                                          hull.angle),
 "wheels": [{"x", "y", "s", "c", "phase"} x 4]  (Car.wheels order),
 "t", "true_speed", "omega": [4], "steer_angle" (wheels[0].joint.angle),
 "angular_velocity" (hull), "reward",
 "bg", "grass": [r, g, b],
 "polys": [[[x, y] x 4], [r, g, b]], ...]  (env.road_poly, current colours),
 "hull_shapes": [[[x, y], ...] x 4], "wheel_shape": [[x, y] x 4]
                                         (f.shape.vertices as Box2D keeps them),
 "obs": hex of the 96*96*3 observation bytes (HWC, row 0 at the top)}

Every float is `float.hex()`, so the scene is bit-exact. The values are the
ones `_render` saw: they are captured inside `_render` (the step's -0.1 is
subtracted from `env.reward` after the frame is drawn, and the contact
listener recolours tiles during `world.Step`, before it).
"""

import json
import os
import sys

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import gymnasium  # noqa: E402
import numpy as np  # noqa: E402

STEPS = (0, 1, 10, 25, 50, 100, 200, 300)


def drive(step):
    """Step `step`'s action (steer, gas, brake), step 1 being the first."""
    if step <= 60:
        return (0.0, 1.0, 0.0)  # straight along the road
    phase = (step - 61) // 30
    steer = 1.0 if phase % 2 == 0 else -1.0
    gas = 0.5 if phase % 3 != 2 else 0.0
    brake = 0.6 if phase % 3 == 2 else 0.0
    return (steer, gas, brake)


def idle(step):
    """As `drive`, for the "idle" policy."""
    if step <= 100:
        return (0.0, 0.0, 0.0)  # -0.1 a step: the reward goes below zero
    phase = (step - 101) // 40
    return (0.8 if phase % 2 == 0 else -0.3, 0.4, 0.0)


POLICIES = {"drive": drive, "idle": idle}


def h(v):
    return float(v).hex()


def pose(body):
    tr = body.transform
    return {
        "x": h(tr.position[0]),
        "y": h(tr.position[1]),
        "s": h(tr.q.s),
        "c": h(tr.q.c),
    }


def scene(env):
    car = env.car
    hull = dict(pose(car.hull), angle=h(car.hull.angle))
    wheels = [dict(pose(w), phase=h(w.phase)) for w in car.wheels]
    v = car.hull.linearVelocity
    # As `_render_indicators` computes it (NumPy on the f32 components).
    true_speed = np.sqrt(np.square(v[0]) + np.square(v[1]))
    return {
        "hull": hull,
        "wheels": wheels,
        "t": h(env.t),
        "true_speed": h(true_speed),
        "omega": [h(w.omega) for w in car.wheels],
        "steer_angle": h(car.wheels[0].joint.angle),
        "angular_velocity": h(car.hull.angularVelocity),
        "reward": h(env.reward),
        "bg": [h(c) for c in env.bg_color],
        "grass": [h(c) for c in env.grass_color],
        "polys": [
            [[[h(x), h(y)] for x, y in verts], [h(c) for c in color]]
            for verts, color in env.road_poly
        ],
        "hull_shapes": [
            [[h(x), h(y)] for x, y in f.shape.vertices] for f in car.hull.fixtures
        ],
        "wheel_shape": [
            [h(x), h(y)] for x, y in car.wheels[0].fixtures[0].shape.vertices
        ],
    }


def main():
    env = gymnasium.make("CarRacing-v3", continuous=True).unwrapped
    render = env._render
    seen = {}

    def capturing(mode):
        seen["scene"] = scene(env)
        return render(mode)

    env._render = capturing
    for arg in sys.argv[1:]:
        seed, policy = arg.split(":")
        seed = int(seed)
        action = POLICIES[policy]
        obs, _ = env.reset(seed=seed)
        for step in range(max(STEPS) + 1):
            if step > 0:
                obs, _, terminated, truncated, _ = env.step(
                    np.array(action(step), dtype=np.float32)
                )
                assert not (terminated or truncated), (seed, step)
            if step in STEPS:
                line = dict(seed=seed, policy=policy, step=step, **seen["scene"])
                line["obs"] = np.ascontiguousarray(obs, dtype=np.uint8).tobytes().hex()
                print(json.dumps(line))
    env.close()


if __name__ == "__main__":
    main()
