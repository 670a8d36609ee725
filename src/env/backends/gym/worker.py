# hirl Gymnasium worker: runs environment copies for the Rust bridge
# (src/env/backends/gym). Started as `python -u -c <this file>`; speaks the
# binary protocol of src/env/backends/gym/wire.rs over its stdin/stdout.
#
# Every message is a 5-byte header (u8 op or status, u32 LE payload length)
# and a payload. Requests: b'I' init (JSON), b'R' reset, b'S' step,
# b'A' step with same-step autoreset, b'G' get RNGs, b'H' set RNGs,
# b'P' replay a checkpoint tape, b'F' render frames, b'Q' quit (b'K': die
# at once, for tests).
# Replies: status 0 (payload as described at each handler) or 1 (a JSON
# error {"type", "message", "traceback", "phase"}).
#
# Library output must never reach the protocol stream: fd 1 is pointed at
# stderr before anything is imported, and fd 0 at /dev/null.
import os
import struct
import sys

# SIGINT, SIGTERM and SIGUSR1 go to the whole process group: the Rust
# parent decides what they mean (checkpoint at the next step) and starts
# this worker with them ignored (src/env/backends/gym/worker.rs); the worker
# keeps serving and exits when its stdin closes.

_IN = os.fdopen(os.dup(0), "rb")
_OUT = os.fdopen(os.dup(1), "wb")
os.dup2(2, 1)
_null = os.open(os.devnull, os.O_RDONLY)
os.dup2(_null, 0)
sys.stdout = sys.stderr

import json  # noqa: E402
import traceback  # noqa: E402

np = None  # numpy, imported at init so that a missing package is reported


def read_exact(n):
    data = _IN.read(n)
    if data is None or len(data) < n:
        sys.exit(0)
    return data


def send(status, payload):
    _OUT.write(struct.pack("<BI", status, len(payload)))
    _OUT.write(payload)
    _OUT.flush()


# ---------------------------------------------------------------- spaces


def describe_space(space, what):
    import gymnasium as gym

    if isinstance(space, gym.spaces.Discrete):
        return {"kind": "discrete", "n": int(space.n), "start": int(space.start)}, b""
    if isinstance(space, gym.spaces.Box):
        dtype = "u8" if space.dtype == np.uint8 else "f32"
        if what == "action" and dtype != "f32":
            raise TypeError("hirl bridge: integer Box action spaces are not supported")
        low = np.asarray(space.low, dtype=np.float32).reshape(-1)
        high = np.asarray(space.high, dtype=np.float32).reshape(-1)
        desc = {"kind": "box", "shape": [int(s) for s in space.shape], "dtype": dtype}
        return desc, low.tobytes() + high.tobytes()
    raise TypeError(
        "hirl bridge: %s space %r is not supported (Box and Discrete only)" % (what, space)
    )


# ---------------------------------------------------------------- RNG records
# tag u8 (0 never seeded, 1 PCG64, 2 unsupported), state lo/hi u64,
# inc lo/hi u64, has_uint32 u8, uinteger u32: 38 bytes.

RNG_FMT = "<BQQQQBI"
RNG_LEN = struct.calcsize(RNG_FMT)
M64 = (1 << 64) - 1


def pack_rng(gen):
    if gen is None:
        return struct.pack(RNG_FMT, 0, 0, 0, 0, 0, 0, 0)
    if gen is False or type(gen.bit_generator).__name__ != "PCG64":
        return struct.pack(RNG_FMT, 2, 0, 0, 0, 0, 0, 0)
    st = gen.bit_generator.state
    s, inc = int(st["state"]["state"]), int(st["state"]["inc"])
    return struct.pack(
        RNG_FMT, 1, s & M64, s >> 64, inc & M64, inc >> 64,
        int(st["has_uint32"]), int(st["uinteger"]),
    )


def unpack_rng(buf):
    tag, slo, shi, ilo, ihi, has, u = struct.unpack(RNG_FMT, buf)
    if tag == 0:
        return None
    gen = np.random.Generator(np.random.PCG64(0))
    gen.bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {"state": slo | (shi << 64), "inc": ilo | (ihi << 64)},
        "has_uint32": has,
        "uinteger": u,
    }
    return gen


# ---------------------------------------------------------------- copies


class GymCopy:
    """A plain `gym.make` environment."""

    def __init__(self, env, checkpoints):
        self.env = env
        self.checkpoints = checkpoints

    def reset(self, seed):
        obs, _ = self.env.reset(seed=seed)
        return obs

    def step(self, action):
        obs, r, term, trunc, _ = self.env.step(action)
        return obs, float(r), bool(term), bool(trunc)

    def get_rng(self):
        if not self.checkpoints:
            return False
        return getattr(self.env.unwrapped, "_np_random", None)

    def set_rng(self, gen):
        self.env.unwrapped._np_random = gen

    def render(self):
        if getattr(self.env, "render_mode", None) != "rgb_array":
            raise ValueError(
                "hirl bridge: this env was made without render_mode='rgb_array' "
                "(pass it in the env kwargs to get frames)"
            )
        return self.env.render()

    def close(self):
        self.env.close()


class AtariCopy(GymCopy):
    """XuanCe 1.4.4's PPO Atari preprocessing (written anew): the ALE env is
    made with obs_type="grayscale", frameskip 4 (no max-pooling) and sticky
    actions 0.25; frames are resized to 84x84 with cv2.INTER_AREA and the last
    4 are stacked (shape (4, 84, 84), oldest first); a real reset takes
    0..noop_max-1 NOOPs then FIRE. Training mode ends an episode at a life
    loss (the next reset only steps NOOP, as XuanCe does) and clips rewards by
    sign; evaluation mode plays whole games with raw rewards, presses FIRE
    once after each life loss that leaves the game running (in games with a
    FIRE action, as SB3's FireResetEnv does at the reset its EpisodicLifeEnv
    makes after a life loss; `fire_on_life_loss`), and every reset is a real
    one (an evaluation may cut a game short)."""

    def __init__(self, env, train, noop_max, fire, stack, fire_on_life_loss):
        super().__init__(env, False)
        import cv2

        self.cv2 = cv2
        self.train = train
        self.noop_max = noop_max
        self.fire = fire and "FIRE" in env.unwrapped.get_action_meanings()
        self.fire_on_life_loss = self.fire and fire_on_life_loss and not train
        self.stack = stack
        self.frames = []
        self.real_done = True
        self.lives = 0

    def frame(self, obs):
        return self.cv2.resize(obs, (84, 84), interpolation=self.cv2.INTER_AREA)

    def obs(self):
        return np.stack(self.frames, axis=0)

    def reset(self, seed):
        obs = None
        if self.train and not (self.real_done or seed is not None):
            # after a life loss (training variant): one NOOP in the same game
            obs, _, term, trunc, _ = self.env.step(0)
            if term or trunc:  # that NOOP ended the game: start a real one
                obs = None
        if obs is None:
            obs, _ = self.env.reset(seed=seed)
            rng = self.env.unwrapped.np_random
            n = int(rng.integers(0, self.noop_max)) if self.noop_max > 0 else 0
            for _ in range(n):
                obs, _, term, trunc, _ = self.env.step(0)
                if term or trunc:
                    obs, _ = self.env.reset()
            if self.fire:
                obs, _, term, trunc, _ = self.env.step(1)
                if term or trunc:
                    obs, _ = self.env.reset()
        f = self.frame(obs)
        self.frames = [f] * self.stack
        self.lives = self.env.unwrapped.ale.lives()
        self.real_done = False
        return self.obs()

    def step(self, action):
        obs, r, term, trunc, _ = self.env.step(action)
        self.frames = self.frames[1:] + [self.frame(obs)]
        self.real_done = bool(term or trunc)
        lives = self.env.unwrapped.ale.lives()
        if self.train:
            if 0 < lives < self.lives:
                term = True
            r = float(np.sign(r))
        elif self.fire_on_life_loss and 0 < lives < self.lives and not self.real_done:
            # evaluation: relaunch after a lost life, so that a policy which
            # never chooses FIRE still ends its game
            obs, r2, term, trunc, _ = self.env.step(1)
            r = float(r) + float(r2)
            self.frames = self.frames[1:] + [self.frame(obs)]
            self.real_done = bool(term or trunc)
            lives = self.env.unwrapped.ale.lives()
        self.lives = lives
        return self.obs(), float(r), bool(term), bool(trunc)


class MetaDriveCopy:
    """One MetaDriveEnv (MetaDrive allows one per process). The reset seed
    seeds a NumPy PCG64 generator (like Gymnasium's np_random); every reset
    draws the scenario index from it, so a run is reproducible from its seed
    and checkpointable through the generator."""

    def __init__(self, config):
        from metadrive.envs.metadrive_env import MetaDriveEnv

        self.env = MetaDriveEnv(config=config)
        self.start = int(self.env.config["start_seed"])
        self.count = int(self.env.config["num_scenarios"])
        self.rng = None
        self.observation_space = self.env.observation_space
        self.action_space = self.env.action_space

    def reset(self, seed):
        if seed is not None:
            self.rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
        elif self.rng is None:
            self.rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(0)))
        scenario = self.start + int(self.rng.integers(0, self.count))
        obs, _ = self.env.reset(seed=scenario)
        return obs

    def step(self, action):
        obs, r, term, trunc, _ = self.env.step(action)
        return obs, float(r), bool(term), bool(trunc)

    def get_rng(self):
        return self.rng

    def set_rng(self, gen):
        self.rng = gen

    def close(self):
        self.env.close()


# ---------------------------------------------------------------- state

COPIES = []
OBS = {}  # "kind", "dtype", "size"
ACT = {}


class InvalidKwargs(Exception):
    pass


class UnknownId(Exception):
    pass


def make_gym(env_id, kwargs):
    import gymnasium as gym

    if env_id.startswith("ALE/"):
        import ale_py

        gym.register_envs(ale_py)
    try:
        spec = gym.spec(env_id)
    except gym.error.Error as e:
        raise UnknownId(str(e))
    try:
        return gym.make(env_id, disable_env_checker=True, **kwargs), spec
    except (TypeError, ValueError, AssertionError, KeyError) as e:
        if kwargs:
            raise InvalidKwargs("%s: %s" % (type(e).__name__, e))
        raise


def handle_init(payload):
    global np
    cfg = json.loads(payload.decode("utf-8"))
    import numpy

    np = numpy
    import gymnasium  # noqa: F401

    kind = cfg["kind"]
    env_id = cfg["id"]
    kwargs = cfg.get("kwargs") or {}
    opts = cfg.get("options") or {}
    max_steps = None
    for _ in range(int(cfg["copies"])):
        if kind == "gym":
            env, spec = make_gym(env_id, kwargs)
            COPIES.append(GymCopy(env, True))
            max_steps = spec.max_episode_steps if "max_episode_steps" not in kwargs else kwargs["max_episode_steps"]
        elif kind == "atari":
            import cv2  # noqa: F401

            base = dict(obs_type="grayscale", frameskip=4, repeat_action_probability=0.25,
                        full_action_space=False)
            base.update(kwargs)
            env, spec = make_gym(env_id, base)
            COPIES.append(AtariCopy(env, bool(opts.get("train", True)),
                                    int(opts.get("noop_max", 30)), bool(opts.get("fire", True)),
                                    int(opts.get("stack", 4)),
                                    bool(opts.get("fire_on_life_loss", True))))
            max_steps = spec.max_episode_steps
        elif kind == "metadrive":
            config = dict(opts.get("config") or {})
            config.update(kwargs)
            try:
                COPIES.append(MetaDriveCopy(config))
            except (KeyError, ValueError, AssertionError, TypeError) as e:
                raise InvalidKwargs("%s: %s" % (type(e).__name__, e))
            max_steps = config.get("horizon")
        else:
            raise ValueError("unknown worker kind %r" % kind)
    first = COPIES[0]
    if kind == "atari":
        stack = first.stack
        obs_desc = {"kind": "box", "shape": [stack, 84, 84], "dtype": "u8"}
        obs_bounds = (np.zeros(stack * 84 * 84, np.float32).tobytes()
                      + np.full(stack * 84 * 84, 255, np.float32).tobytes())
        act_space = first.env.action_space
    else:
        env = first.env
        obs_desc, obs_bounds = describe_space(env.observation_space, "observation")
        act_space = env.action_space
    act_desc, act_bounds = describe_space(act_space, "action")
    OBS.update(obs_desc)
    OBS["size"] = 1 if obs_desc["kind"] == "discrete" else int(np.prod(obs_desc["shape"]))
    ACT.update(act_desc)
    ACT["size"] = 1 if act_desc["kind"] == "discrete" else int(np.prod(act_desc["shape"]))
    ACT["np_shape"] = tuple(act_desc.get("shape", ()))
    ACT["np_dtype"] = act_space.dtype
    reply = {
        "observation": obs_desc,
        "action": act_desc,
        "max_episode_steps": max_steps,
        "checkpoints": kind != "atari",
        "versions": versions(),
    }
    body = json.dumps(reply).encode("utf-8")
    return struct.pack("<I", len(body)) + body + obs_bounds + act_bounds


def versions():
    out = {"python": sys.version.split()[0], "numpy": np.__version__}
    for name in ("gymnasium", "mujoco", "Box2D", "ale_py", "metadrive"):
        mod = sys.modules.get(name)
        if mod is not None:
            out[name] = getattr(mod, "__version__", "?")
    return out


def encode_obs(obs):
    if OBS["kind"] == "discrete":
        return struct.pack("<f", float(int(obs) - OBS["start"]))
    if OBS["dtype"] == "u8":
        return np.ascontiguousarray(obs, dtype=np.uint8).tobytes()
    return np.ascontiguousarray(obs, dtype=np.float32).tobytes()


def decode_actions(buf):
    n = len(COPIES)
    if ACT["kind"] == "discrete":
        vals = struct.unpack("<%dq" % n, buf[: 8 * n])
        return [int(v) + ACT["start"] for v in vals]
    flat = np.frombuffer(buf, dtype=np.float32, count=n * ACT["size"])
    return [
        flat[i * ACT["size"]:(i + 1) * ACT["size"]].astype(ACT["np_dtype"]).reshape(ACT["np_shape"])
        for i in range(n)
    ]


def handle_reset(payload):
    # per copy: u8 has_seed, u64 seed. Reply: the copies' observations.
    out = []
    for i, c in enumerate(COPIES):
        has, seed = struct.unpack_from("<BQ", payload, 9 * i)
        out.append(encode_obs(c.reset(seed if has else None)))
    return b"".join(out)


def handle_step(payload, autoreset):
    # Reply: n f64 rewards, n u8 flags (1 terminated, 2 truncated), the n
    # observations; with autoreset, then for each ended copy (in order) its
    # final observation and its RNG record before the reset.
    actions = decode_actions(payload)
    rewards, flags, obs, tail = [], [], [], []
    for c, a in zip(COPIES, actions):
        o, r, term, trunc = c.step(a)
        rewards.append(r)
        flags.append((1 if term else 0) | (2 if trunc else 0))
        if autoreset and (term or trunc):
            tail.append(encode_obs(o))
            tail.append(pack_rng(c.get_rng()))
            o = c.reset(None)
        obs.append(encode_obs(o))
    n = len(COPIES)
    return struct.pack("<%dd%dB" % (n, n), *rewards, *flags) + b"".join(obs) + b"".join(tail)


def handle_get_rng(_payload):
    return b"".join(pack_rng(c.get_rng()) for c in COPIES)


def handle_set_rng(payload):
    for i, c in enumerate(COPIES):
        c.set_rng(unpack_rng(payload[i * RNG_LEN:(i + 1) * RNG_LEN]))
    return b""


def handle_replay(payload):
    # per copy: RNG record, u8 has_seed, u64 seed, u32 count, count actions
    # (i64, or f32 * action size). Sets the RNG, resets, replays the actions
    # without autoreset; replies with the observations.
    out, at = [], 0
    for c in COPIES:
        gen = unpack_rng(payload[at:at + RNG_LEN])
        at += RNG_LEN
        has, seed, count = struct.unpack_from("<BQI", payload, at)
        at += 13
        c.set_rng(gen)
        o = c.reset(seed if has else None)
        for _ in range(count):
            if ACT["kind"] == "discrete":
                (v,) = struct.unpack_from("<q", payload, at)
                at += 8
                a = int(v) + ACT["start"]
            else:
                k = ACT["size"]
                a = np.frombuffer(payload, dtype=np.float32, count=k, offset=at)
                a = a.astype(ACT["np_dtype"]).reshape(ACT["np_shape"])
                at += 4 * k
            o, _, _, _ = c.step(a)
        out.append(encode_obs(o))
    return b"".join(out)


def handle_render(_payload):
    # per copy: u32 height, u32 width, height * width * 3 RGB bytes
    out = []
    for c in COPIES:
        if not hasattr(c, "render"):
            raise TypeError("hirl bridge: %s draws no rgb_array frames" % type(c).__name__)
        frame = np.ascontiguousarray(c.render(), dtype=np.uint8)
        if frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError("hirl bridge: render() gave shape %r, not (h, w, 3)" % (frame.shape,))
        out.append(struct.pack("<II", frame.shape[0], frame.shape[1]) + frame.tobytes())
    return b"".join(out)


def error_payload(e, phase):
    kind = type(e).__name__
    if isinstance(e, InvalidKwargs):
        kind = "InvalidKwargs"
    elif isinstance(e, UnknownId):
        kind = "UnknownId"
    info = {
        "type": kind,
        "message": str(e),
        "traceback": traceback.format_exc(limit=8),
        "phase": phase,
        "module": getattr(e, "name", None) if isinstance(e, ImportError) else None,
    }
    return json.dumps(info).encode("utf-8")


def main():
    handlers = {
        ord("I"): ("init", handle_init),
        ord("R"): ("reset", handle_reset),
        ord("S"): ("step", lambda p: handle_step(p, False)),
        ord("A"): ("step", lambda p: handle_step(p, True)),
        ord("G"): ("rng", handle_get_rng),
        ord("H"): ("rng", handle_set_rng),
        ord("P"): ("replay", handle_replay),
        ord("F"): ("render", handle_render),
    }
    while True:
        op, length = struct.unpack("<BI", read_exact(5))
        payload = read_exact(length) if length else b""
        if op == ord("Q"):
            break
        if op == ord("K"):  # test hook: die abruptly, as a crashed simulator would
            os._exit(3)
        phase, fn = handlers.get(op, ("protocol", None))
        try:
            if fn is None:
                raise ValueError("unknown op %r" % op)
            reply = fn(payload)
        except Exception as e:  # noqa: BLE001 - every error goes back to Rust
            send(1, error_payload(e, phase))
            continue
        send(0, reply)
    for c in COPIES:
        try:
            c.close()
        except Exception:  # noqa: BLE001
            pass


main()
