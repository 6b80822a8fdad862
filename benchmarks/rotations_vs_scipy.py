"""Our rotations (flowangles.model.rotations) against scipy.spatial.transform.Rotation (issue 16).

The flight-path reconstruction (:mod:`flowangles.model.kinematics`, called by the FPR model of
the output error method) converts between quaternions, rotation matrices, Euler angles and
rotation vectors on every sample of every maneuver, at every Gauss-Newton iteration, run by
run of about 32 768 samples (``flowangles.model.fpr_model.CHUNK_SAMPLES``). This script times
each of those conversions both ways on N samples (default 32 768, a run, and 64 000, about the
default campaign's 32 dynamic maneuvers at once) and checks that they agree to 1e-12:

* euler_to_quat, quat_to_euler, quat_to_matrix, quat_rotate (``q v q*``, and its inverse
  ``q* v q`` as kinematics calls it), quat_multiply, quat_from_rotvec;
* not compared: ``prefix_product`` (the ordered product of the per-step quaternions along a
  maneuver, log2(N) vectorized passes), which scipy has no vectorized form of, and ``cross``,
  ``skew``, ``euler_rate_matrix``, which are not rotations.

Times are CPU milliseconds per call (resource.getrusage, user + system of this process), the
best of --repeat batches; scipy's include building the Rotation from our arrays, as a caller
of ours would have to. Quaternions are ``[w, x, y, z]`` in ours and ``scalar_first=True`` for
scipy; a quaternion and its negative are the same rotation, so they are compared up to sign.
Last, the CPU time of importing ``scipy.spatial.transform`` in a fresh process that has
imported numpy (what using scipy's Rotation would add to every ``flowangles calibrate``, which
imports no scipy otherwise).

    python benchmarks/rotations_vs_scipy.py [--samples N [N ...]] [--repeat R] [--seed S]

Exit status 1 if any pair disagrees by more than 1e-12.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys

import numpy as np
from scipy.spatial.transform import Rotation

from flowangles.model import rotations as ours

TOL = 1e-12


def cpu() -> float:
    """CPU seconds of this process (user + system, resource.getrusage: microseconds, where
    os.times counts 10 ms ticks)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def best_cpu(f, repeat: int) -> float:
    """The smallest CPU time per call of f() [s] over `repeat` batches of calls, each batch
    at least 50 ms of CPU."""
    t0 = cpu()
    f()
    calls = 1
    while cpu() - t0 < 0.05:
        f()
        calls += 1
    best = np.inf
    for _ in range(repeat):
        t0 = cpu()
        for _ in range(calls):
            f()
        best = min(best, (cpu() - t0) / calls)
    return best


def up_to_sign(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference of quaternions a, b, each row's sign chosen to agree."""
    s = np.sign(np.sum(a * b, axis=-1, keepdims=True))
    return float(np.max(np.abs(a - s * b)))


def diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference of two arrays."""
    return float(np.max(np.abs(a - b)))


def cases(n: int, seed: int):
    """(name, ours(), scipy(), difference of the two results) for each operation."""
    rng = np.random.default_rng(seed)
    phi = rng.uniform(-1.2, 1.2, n)
    theta = rng.uniform(-1.2, 1.2, n)   # away from the Euler singularity at +-90 deg
    psi = rng.uniform(-np.pi, np.pi, n)
    q = ours.euler_to_quat(phi, theta, psi)
    q2 = ours.euler_to_quat(*rng.uniform(-1.0, 1.0, (3, n)))
    v = rng.normal(size=(n, 3)) * 50.0
    rv = rng.normal(size=(n, 3)) * 0.02   # per-step rotation vectors (rate x dt)
    zyx = np.stack([psi, theta, phi], axis=-1)

    def rot(a):
        return Rotation.from_quat(a, scalar_first=True)

    yield ("euler_to_quat", lambda: ours.euler_to_quat(phi, theta, psi),
           lambda: Rotation.from_euler("ZYX", zyx).as_quat(scalar_first=True), up_to_sign)
    yield ("quat_to_euler", lambda: ours.quat_to_euler(q),
           lambda: rot(q).as_euler("ZYX")[:, ::-1], diff)
    yield ("quat_to_matrix", lambda: ours.quat_to_matrix(q), lambda: rot(q).as_matrix(), diff)
    yield ("quat_rotate q v q*", lambda: ours.quat_rotate(q, v), lambda: rot(q).apply(v), diff)
    yield ("quat_rotate q* v q", lambda: ours.quat_rotate(ours.quat_conjugate(q), v),
           lambda: rot(q).apply(v, inverse=True), diff)
    yield ("quat_multiply", lambda: ours.quat_multiply(q, q2),
           lambda: (rot(q) * rot(q2)).as_quat(scalar_first=True), up_to_sign)
    yield ("quat_from_rotvec", lambda: ours.quat_from_rotvec(rv),
           lambda: Rotation.from_rotvec(rv).as_quat(scalar_first=True), up_to_sign)


_IMPORT = """
import resource
import numpy
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
c0 = cpu()
import scipy.spatial.transform
print(cpu() - c0)
"""


def scipy_import_cpu() -> float:
    """CPU seconds of ``import scipy.spatial.transform`` in a fresh process, numpy imported."""
    out = subprocess.run([sys.executable, "-c", _IMPORT], capture_output=True, text=True,
                         check=True)
    return float(out.stdout.split()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, nargs="+", default=[32_768, 64_000])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    worst = 0.0
    for n in a.samples:
        print(f"{n} samples, CPU time per call (getrusage user+system, "
              f"best of {a.repeat} batches)")
        print(f"{'operation':34s} {'ours ms':>9s} {'scipy ms':>9s} {'scipy/ours':>10s} "
              f"{'max |diff|':>10s}")
        for name, f_ours, f_scipy, compare in cases(n, a.seed):
            d = compare(f_ours(), f_scipy())
            worst = max(worst, d)
            t_o, t_s = best_cpu(f_ours, a.repeat), best_cpu(f_scipy, a.repeat)
            print(f"{name:34s} {t_o * 1e3:9.3f} {t_s * 1e3:9.3f} {t_s / t_o:10.2f} {d:10.1e}")
        print()
    print("import scipy.spatial.transform in a fresh process (numpy imported): "
          f"{scipy_import_cpu():.2f} s CPU")
    ok = worst <= TOL
    print(f"largest difference {worst:.1e} ({'within' if ok else 'OUTSIDE'} {TOL:.0e})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
