"""Benchmark: one particle step (gravity + drag + ground plane with exact time of impact), numpy vs C.

Runs ``step_euler`` / ``step_rk4`` of procc's particle kernel on N particles followed by
``resolve_collisions`` against the plane y = 0, and the same step written in C (compiled here
with ``gcc -O2``) on the same input.  Prints the best-of-R time of each and the ratio
numpy / C (targets: Euler <= 4x, RK4 <= 8x), and checks that both computed the same numbers.
Times are process CPU time on one core (OpenBLAS is limited to one thread), so other jobs on
a shared machine do not skew the ratio.

    python benchmarks/bench_particles.py [--quick] [--n N] [--repeat R]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # compare one core with one core

import argparse  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from procc.compiler.kernels import collide as Co  # noqa: E402
from procc.compiler.kernels import forces as Fo  # noqa: E402
from procc.compiler.kernels import integrate as Int  # noqa: E402

DT = 1.0 / 240.0
DRAG = 0.1
RESTITUTION = 0.5
GRAVITY = -9.81

C_SOURCE = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const double G = %(g)r, K = %(k)r, C = %(c)r, H = %(h)r;

static double now(void) {
    struct timespec t; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); return t.tv_sec + 1e-9 * t.tv_nsec;
}
static void accel(const double *v, double *a) { a[0] = -K * v[0]; a[1] = G - K * v[1]; a[2] = -K * v[2]; }

/* smallest root of a t^2 + b t + c in [0, hi], or -1 */
static double root(double a, double b, double c, double hi) {
    double disc = b * b - 4 * a * c, best = -1;
    if (disc < 0) return -1;
    double sq = sqrt(disc), q = -0.5 * (b + (b >= 0 ? sq : -sq));
    double r[2] = {a != 0 ? q / a : -1, q != 0 ? c / q : -1};
    for (int i = 0; i < 2; i++)
        if (r[i] >= 0 && r[i] <= hi && (best < 0 || r[i] < best)) best = r[i];
    return best;
}

/* ground plane y = 0 with exact time of impact for the step's ballistic motion */
static void collide(const double *x0, const double *v0, double *x, double *v) {
    if (x[1] >= 0) return;
    double a[3], tau;
    for (int c = 0; c < 3; c++) a[c] = (v[c] - v0[c]) / H;
    tau = x0[1] <= 0 ? 0 : root(0.5 * a[1], v0[1], x0[1], H);
    if (tau < 0) tau = H * x0[1] / (x0[1] - x[1]);
    double xh[3], vh[3], rest = H - tau;
    for (int c = 0; c < 3; c++) {
        xh[c] = x0[c] + v0[c] * tau + 0.5 * a[c] * tau * tau;
        vh[c] = v0[c] + a[c] * tau;
    }
    if (xh[1] < 0) xh[1] = 0;
    if (vh[1] < 0) vh[1] = -C * vh[1];
    for (int c = 0; c < 3; c++) {
        x[c] = xh[c] + vh[c] * rest + 0.5 * a[c] * rest * rest;
        v[c] = vh[c] + a[c] * rest;
    }
    if (x[1] < 0) { x[1] = 0; if (v[1] < 0) v[1] = 0; }
}

static void euler(double *x, double *v, long n) {
    for (long i = 0; i < n; i++) {
        double *p = x + 3 * i, *q = v + 3 * i, x0[3], v0[3], a[3];
        memcpy(x0, p, sizeof x0); memcpy(v0, q, sizeof v0);
        accel(q, a);
        for (int c = 0; c < 3; c++) { p[c] += H * v0[c]; q[c] += H * a[c]; }
        collide(x0, v0, p, q);
    }
}

static void rk4(double *x, double *v, long n) {
    for (long i = 0; i < n; i++) {
        double *p = x + 3 * i, *q = v + 3 * i, x0[3], v0[3];
        double a1[3], a2[3], a3[3], a4[3], v2[3], v3[3], v4[3];
        memcpy(x0, p, sizeof x0); memcpy(v0, q, sizeof v0);
        accel(q, a1);
        for (int c = 0; c < 3; c++) v2[c] = q[c] + 0.5 * H * a1[c];
        accel(v2, a2);
        for (int c = 0; c < 3; c++) v3[c] = q[c] + 0.5 * H * a2[c];
        accel(v3, a3);
        for (int c = 0; c < 3; c++) v4[c] = q[c] + H * a3[c];
        accel(v4, a4);
        for (int c = 0; c < 3; c++) {
            p[c] += H / 6 * (q[c] + 2 * v2[c] + 2 * v3[c] + v4[c]);
            q[c] += H / 6 * (a1[c] + 2 * a2[c] + 2 * a3[c] + a4[c]);
        }
        collide(x0, v0, p, q);
    }
}

int main(int argc, char **argv) {
    long n = atol(argv[2]); int reps = atoi(argv[3]); int use_rk4 = argv[4][0] == 'r';
    double *x0 = malloc(n * 24), *v0 = malloc(n * 24), *x = malloc(n * 24), *v = malloc(n * 24);
    FILE *f = fopen(argv[1], "rb");
    if (fread(x0, 24, n, f) != (size_t)n || fread(v0, 24, n, f) != (size_t)n) return 1;
    fclose(f);
    double best = 1e30;
    for (int r = 0; r < reps; r++) {
        memcpy(x, x0, n * 24); memcpy(v, v0, n * 24);
        double t0 = now();
        if (use_rk4) rk4(x, v, n); else euler(x, v, n);
        double t = now() - t0;
        if (t < best) best = t;
    }
    f = fopen(argv[5], "wb"); fwrite(x, 24, n, f); fwrite(v, 24, n, f); fclose(f);
    printf("%%.9f\n", best);
    return 0;
}
"""


def build_c(workdir: Path) -> Path:
    src = workdir / "step.c"
    src.write_text(C_SOURCE % {"g": GRAVITY, "k": DRAG, "c": RESTITUTION, "h": DT})
    exe = workdir / "step"
    subprocess.run(["gcc", "-O2", "-o", str(exe), str(src), "-lm"], check=True)
    return exe


def run_c(
    exe: Path, workdir: Path, x: np.ndarray, v: np.ndarray, repeat: int, method: str
) -> tuple[float, np.ndarray, np.ndarray]:
    data, out = workdir / "in.bin", workdir / "out.bin"
    with open(data, "wb") as fh:
        fh.write(np.ascontiguousarray(x).tobytes())
        fh.write(np.ascontiguousarray(v).tobytes())
    res = subprocess.run(
        [str(exe), str(data), str(len(x)), str(repeat), method, str(out)],
        check=True,
        capture_output=True,
        text=True,
    )
    raw = np.fromfile(out, dtype=np.float64).reshape(2, -1, 3)
    return float(res.stdout), raw[0], raw[1]


def run_numpy(x: np.ndarray, v: np.ndarray, repeat: int, method: str) -> tuple[float, np.ndarray, np.ndarray]:
    field = Fo.ForceField([Fo.Gravity((0.0, GRAVITY, 0.0)), Fo.Drag(DRAG)], np.ones(len(x)))
    plane = [Co.PlaneCollider((0.0, 1.0, 0.0), 0.0, restitution=RESTITUTION)]
    stepper = Int.step_rk4 if method == "rk4" else Int.step_euler
    work = Int.Workspace()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        x1, v1 = stepper(field, 0.0, x, v, DT, work=work)
        Co.resolve_collisions(plane, x, v, x1, v1, DT)
        best = min(best, time.process_time() - t0)
    return best, x1.copy(), v1.copy()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100k particles, 3 repeats")
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=9)
    args = parser.parse_args()
    n, repeat = (100_000, 3) if args.quick else (args.n, args.repeat)
    if shutil.which("gcc") is None:
        sys.exit("gcc is needed for the C baseline")
    rng = np.random.default_rng(1)
    x = rng.uniform(0.0, 1.0, size=(n, 3))
    v = rng.uniform(-0.5, 0.5, size=(n, 3))
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        exe = build_c(workdir)
        print(f"particles: {n}, dt = 1/240, gravity + drag {DRAG} + plane y = 0 (restitution {RESTITUTION})")
        for method, target in (("euler", 4.0), ("rk4", 8.0)):
            tc, xc, vc = run_c(exe, workdir, x, v, repeat, method)
            tn, xn, vn = run_numpy(x, v, repeat, method)
            hits = int(np.sum(x[:, 1] + DT * v[:, 1] < 0.0))
            err = max(float(np.abs(xn - xc).max()), float(np.abs(vn - vc).max()))
            print(
                f"{method:6s} numpy {tn * 1e3:8.2f} ms   C -O2 {tc * 1e3:8.2f} ms   ratio {tn / tc:5.2f}x "
                f"(target <= {target:.0f}x)   max |numpy - C| = {err:.1e}   ~{hits} impacts"
            )


if __name__ == "__main__":
    main()
