"""Gymnasium's CarRacing-v3 under a given action sequence, for
tests/carracing_native.rs.

Usage: carracing_rollout.py <seed> <continuous 0/1> <frames: comma-separated
steps> <actions>, where <actions> is `;`-separated steps, each one integer
(discrete) or three comma-separated floats (continuous, given to the env as
float32). Prints one JSON line per step, reset's first (step 0): the hull's
position, angle, velocity and angular velocity, each wheel's omega and phase,
the front-left joint angle, tiles visited, env.reward, the step's reward and
termination, every float as float.hex(); and the observation as hex bytes on
the steps listed in <frames>. Stops at termination.
"""

import json
import sys

import gymnasium
import numpy as np


def car_state(env):
    car = env.car
    hull = car.hull
    return {
        "position": [float(hull.position[0]).hex(), float(hull.position[1]).hex()],
        "angle": float(hull.angle).hex(),
        "velocity": [
            float(hull.linearVelocity[0]).hex(),
            float(hull.linearVelocity[1]).hex(),
        ],
        "angular_velocity": float(hull.angularVelocity).hex(),
        "omega": [float(w.omega).hex() for w in car.wheels],
        "phase": [float(w.phase).hex() for w in car.wheels],
        "steering": float(car.wheels[0].joint.angle).hex(),
        "tiles_visited": env.tile_visited_count,
        "tiles": len(env.track),
        "score": float(env.reward).hex(),
    }


def main():
    seed, continuous = int(sys.argv[1]), sys.argv[2] == "1"
    frames = {int(s) for s in sys.argv[3].split(",") if s}
    actions = [a for a in sys.argv[4].split(";") if a]
    env = gymnasium.make("CarRacing-v3", continuous=continuous).unwrapped
    obs, _ = env.reset(seed=seed)
    line = {"step": 0, **car_state(env)}
    if 0 in frames:
        line["frame"] = obs.tobytes().hex()
    print(json.dumps(line))
    for i, a in enumerate(actions, start=1):
        if continuous:
            action = np.array([float(v) for v in a.split(",")], dtype=np.float32)
        else:
            action = int(a)
        obs, reward, terminated, truncated, _ = env.step(action)
        line = {
            "step": i,
            **car_state(env),
            "reward": float(reward).hex(),
            "terminated": bool(terminated),
        }
        if i in frames:
            line["frame"] = obs.tobytes().hex()
        print(json.dumps(line))
        if terminated:
            break


if __name__ == "__main__":
    main()
