#!/usr/bin/env bash
# Creates <repo>/.venv-envs, the Python the Gymnasium bridge (src/env/backends/gym)
# runs: Python 3.11 with gymnasium 1.4.0, Box2D 2.3.10, ale-py 0.12.1 (ROMs
# included), mujoco 3.17.0, metadrive-simulator 0.4.3, numpy 2.4.6 (the
# MuJoCo goldens' version; metadrive 0.4.3 accepts it), tensorboard 2.22.0
# and safetensors 0.8.0 (the checkers of tests/tensorboard.rs and
# tests/safetensors.rs, tests/python/) and the rest of the
# dependency tree pinned below; applies MetaDrive's offline asset step
# (docs/bridge.md, "MetaDrive offline"); verifies every env family by making
# and stepping it.
#
# Idempotent: a finished venv whose stamp matches these pins is only
# re-verified. Quiet unless something fails; prints how long it took.
# Environment: PYTHON3_11 (interpreter to build from, default python3.11),
# HIRL_ENVS_VENV (venv path, default <repo>/.venv-envs).
set -euo pipefail
start=$(date +%s)
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv="${HIRL_ENVS_VENV:-$repo/.venv-envs}"
py311="${PYTHON3_11:-python3.11}"
log="$(mktemp -t hirl-setup-envs.XXXXXX)"
trap 'rm -f "$log" "$log.req"' EXIT

fail() {
  echo "setup-python-envs: $1" >&2
  [ -s "$log" ] && { echo "--- log ---" >&2; tail -n 60 "$log" >&2; }
  exit 1
}

command -v "$py311" >/dev/null 2>&1 || fail "$py311 not found (MetaDrive 0.4.3 needs Python 3.11; set PYTHON3_11)"
"$py311" -c 'import sys; assert sys.version_info[:2] == (3, 11), sys.version' >>"$log" 2>&1 \
  || fail "$py311 is not Python 3.11"

# Every package of the venv, pinned (pip freeze of the verified venv).
cat >"$log.req" <<'PINS'
absl-py==2.5.1
ale-py==0.12.1
asttokens==3.0.2
Box2D==2.3.10
certifi==2026.10.19.post1
charset-normalizer==3.5.3
cloudpickle==3.1.3
contourpy==1.3.3
cycler==0.12.1
etils==1.15.0
executing==2.3.0
Farama-Notifications==0.0.6
filelock==4.5.3
fonttools==4.69.1
fsspec==2026.9.0
glfw==2.11.1
grpcio==1.86.0
gymnasium==1.4.0
idna==3.22
ImageIO==2.38.2
ipython==9.19.1
ipython_pygments_lexers==1.2.0
jedi==0.20.2
kiwisolver==1.5.1
lxml==6.2.1
Markdown==3.11.4
MarkupSafe==3.0.4
matplotlib==3.11.2
matplotlib-inline==0.2.2
mediapy==1.2.7
metadrive-simulator==0.4.3
mujoco==3.17.0
numpy==2.4.6
opencv-python==5.1.0.95
packaging==26.4
Panda3D==1.10.13
panda3d-gltf==0.13
panda3d-simplepbr==0.13.1
pandas==3.1.2
parso==0.8.8
pexpect==4.9.0
pillow==13.0.0
platformdirs==4.14.10
progressbar==2.5
prompt_toolkit==3.0.53
protobuf==7.37.0
psutil==7.2.2
ptyprocess==0.7.0
pure_eval==0.2.4
pygame==2.6.1
Pygments==2.21.0
PyOpenGL==4.0.0
pyparsing==3.3.3
python-dateutil==4.0.0
requests==2.34.2
safetensors==0.8.0
scipy==1.17.1
seaborn==0.13.2
shapely==2.2.0
stack-data==0.6.3
tensorboard==2.22.0
tensorboard-data-server==0.7.2
tqdm==4.70.1
traitlets==5.16.1
typing_extensions==4.16.0
tzdata==2026.6
urllib3==2.8.0
wcwidth==0.9.6
websockets==17.4
Werkzeug==3.1.9
yapf==0.43.0
zipp==4.1.2
PINS
stamp="$venv/.hirl-setup-stamp"
want="$(sha256sum "$log.req" | cut -d' ' -f1)"

if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  [ -x "$venv/bin/python" ] || "$py311" -m venv "$venv" >>"$log" 2>&1 || fail "could not create $venv"
  "$venv/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip >>"$log" 2>&1 \
    || fail "pip upgrade failed"
  "$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$log.req" >>"$log" 2>&1 \
    || fail "pip install failed"
  # The build looks for the venv (build.rs: the tests that need it stop
  # being ignored); touching build.rs makes the next cargo build look again.
  touch "$repo/build.rs"
fi

# MetaDrive offline step. MetaDrive 0.4.3 downloads its asset pack (models,
# textures) on first import unless assets/version.txt says 0.4.3 and the
# grass texture file exists. A state-only run (use_render=False) opens
# neither models nor textures (docs/bridge.md), so the marker files suffice.
# A real asset pack, if present, is left alone.
md="$("$venv/bin/python" -c 'import importlib.util, os; print(os.path.dirname(importlib.util.find_spec("metadrive").origin))' 2>>"$log")" \
  || fail "metadrive is not installed in $venv"
if [ ! -f "$md/assets/version.txt" ]; then
  mkdir -p "$md/assets/textures/grass1"
  printf '0.4.3\n' >"$md/assets/version.txt"
  : >"$md/assets/textures/grass1/GroundGrassGreen002_COL_1K.jpg"
fi

# Verify each family: make, reset, step.
"$venv/bin/python" - >>"$log" 2>&1 <<'PY' || fail "verification failed"
import gymnasium as gym, numpy as np, ale_py, cv2
import safetensors.numpy
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
gym.register_envs(ale_py)
assert gym.__version__ == "1.4.0" and np.__version__ == "2.4.6", (gym.__version__, np.__version__)
def run(env, n=20):
    env.reset(seed=0)
    for _ in range(n):
        _, _, te, tr, _ = env.step(env.action_space.sample())
        if te or tr:
            env.reset()
    env.close()
run(gym.make("CartPole-v1"))
run(gym.make("LunarLander-v3"))
run(gym.make("LunarLander-v3", continuous=True))
run(gym.make("BipedalWalker-v3"))
run(gym.make("CarRacing-v3", continuous=False), 5)
run(gym.make("Hopper-v5"))
for g in ["AirRaid", "Alien", "Amidar", "Asteroids", "Breakout", "Centipede", "FishingDerby", "Zaxxon"]:
    run(gym.make(f"ALE/{g}-v5", obs_type="grayscale"), 5)
from metadrive.envs.metadrive_env import MetaDriveEnv
env = MetaDriveEnv(dict(map="XTSC", discrete_action=True, traffic_density=0.5, num_scenarios=10,
                        accident_prob=0.1, horizon=3000, use_render=False, log_level=40))
obs, _ = env.reset(seed=0)
assert obs.shape == (259,), obs.shape
for _ in range(10):
    env.step(env.action_space.sample())
env.close()
PY
echo "$want" >"$stamp"
echo "setup-python-envs: $venv ready in $(( $(date +%s) - start )) s"
