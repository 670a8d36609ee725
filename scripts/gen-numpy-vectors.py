"""Reference vectors from NumPy 2.4.6 for the tests of hirl's NumPy
reproductions (run in a venv with numpy==2.4.6, e.g. .venv-golden):

    python scripts/gen-numpy-vectors.py tests/data

writes numpy_standard_normal.txt (tests/mujoco_ziggurat.rs) and
numpy_sums.txt (tests/mujoco_numpy.rs), all values as hex bit patterns.
"""
import sys

import numpy as np

out = sys.argv[1]

with open(f"{out}/numpy_standard_normal.txt", "w") as f:
    f.write("# numpy 2.4.6: np.random.default_rng(seed).standard_normal(4000) as f64 bit patterns (hex); "
            "made by scripts/gen-numpy-vectors.py\n")
    for s in (0, 1, 12345):
        f.write("seed %d\n" % s)
        for v in np.random.default_rng(s).standard_normal(4000):
            f.write("%016x\n" % np.float64(v).view(np.uint64))

rng = np.random.default_rng(2024)
with open(f"{out}/numpy_sums.txt", "w") as f:
    f.write("# numpy 2.4.6 reference sums (hex bit patterns). Lines: 'f32sq n a... = np.sum(np.square(a))' for float32 a;\n")
    f.write("# 'f64 n a... = np.sum(a)' for float64 a; 'norm n a... = np.linalg.norm(a)' (made by scripts/gen-numpy-vectors.py)\n")
    for n in list(range(1, 20)) + [24, 33, 84, 130, 260]:
        for _ in range(5):
            a = rng.uniform(-1.5, 1.5, n).astype(np.float32)
            s = np.sum(np.square(a))
            f.write("f32sq %d %s = %08x\n" % (n, " ".join("%08x" % x for x in a.view(np.uint32)),
                                              np.float32(s).view(np.uint32)))
            b = rng.standard_normal(n) * rng.uniform(0.1, 300)
            f.write("f64 %d %s = %016x\n" % (n, " ".join("%016x" % x for x in b.view(np.uint64)),
                                             np.float64(np.sum(b)).view(np.uint64)))
    for n in (2, 3):
        for _ in range(200):
            b = rng.standard_normal(n) * rng.uniform(0.01, 3)
            f.write("norm %d %s = %016x\n" % (n, " ".join("%016x" % x for x in b.view(np.uint64)),
                                              np.float64(np.linalg.norm(b)).view(np.uint64)))
