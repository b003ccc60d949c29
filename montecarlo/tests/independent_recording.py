#!/usr/bin/env python3
"""A recording written by an independent program, for a model the project has never seen
(docs/model-files.md, "Recordings"): this script writes the model file and its recording with
its own random numbers and its own Kalman filter, computes the exact batch maximum-likelihood
estimate of theta on the same data, and checks `cmkf estimate` and `cmkf verify` against it:

  1. the "ml" estimate lies within half its own sd of the batch ML estimate, per parameter;
  2. `cmkf verify` evaluates at least 10 checks and passes;
  3. with R x 2 in the filter it fails;
  4. on a multi-rate recording (a measurement every 2nd step) with 30% of one component's cells
     empty, the estimate lies within 4 sd of the truth (1 also runs on it: the same recording).

The model: position p and an Ornstein-Uhlenbeck velocity v driven by a known force u,
  p+ = p + T v + T^2/2 u,  v+ = a v + T u,  a = exp(-T / 20 s),
Q(theta) = theta_1 [T^3/3, T^2/2; T^2/2, T] + theta_2 [T, 0; 0, 0], both p and v measured.
Pure Python (no numpy): the filter is written out for two states.

usage: independent_recording.py CMKF WORKDIR
"""
import json
import math
import os
import random
import subprocess
import sys

T = 0.1
A = math.exp(-T / 20.0)
F = [[1.0, T], [0.0, A]]
B = [0.5 * T * T, T]
PHI = [[[T**3 / 3, T**2 / 2], [T**2 / 2, T]], [[T, 0.0], [0.0, 0.0]]]
R = [0.04, 0.0025]  # diagonal
THETA_TRUE = [0.04, 0.01]
THETA0 = [0.08, 0.02]
X0 = [0.0, 0.0]
P0 = [[1.0, 0.0], [0.0, 0.25]]
EVERY = 2
EPOCHS = 4000
DROP = 0.3  # of the v cells
SEED = 4242


def q_of(theta):
    return [[theta[0] * PHI[0][i][j] + theta[1] * PHI[1][i][j] for j in range(2)] for i in range(2)]


def force(k):
    return 0.5 * math.sin(2 * math.pi * k * T / 17.0) + 0.2 * math.cos(2 * math.pi * k * T / 5.0)


def chol2(M):
    l11 = math.sqrt(M[0][0])
    l21 = M[1][0] / l11
    l22 = math.sqrt(max(M[1][1] - l21 * l21, 0.0))
    return l11, l21, l22


def simulate():
    rng = random.Random(SEED)
    Q = q_of(THETA_TRUE)
    q11, q21, q22 = chol2(Q)
    p11, p21, p22 = chol2(P0)
    n1, n2 = rng.gauss(0, 1), rng.gauss(0, 1)
    x = [X0[0] + p11 * n1, X0[1] + p21 * n1 + p22 * n2]
    rows, inputs, truth = [], [], []
    steps = EVERY * (EPOCHS - 1)
    for k in range(steps + 1):
        if k % EVERY == 0:
            z = [x[0] + math.sqrt(R[0]) * rng.gauss(0, 1), x[1] + math.sqrt(R[1]) * rng.gauss(0, 1)]
            drop = rng.random() < DROP and 0 < k < steps
            rows.append((k, z[0], None if drop else z[1]))
        truth.append((k, x[0], x[1]))
        if k == steps:
            break
        u = force(k)
        inputs.append((k, u))
        n1, n2 = rng.gauss(0, 1), rng.gauss(0, 1)
        w = [q11 * n1, q21 * n1 + q22 * n2]
        x = [x[0] + T * x[1] + B[0] * u + w[0], A * x[1] + B[1] * u + w[1]]
    return rows, inputs


def log_likelihood(theta, rows, inputs, Rf=R):
    """The exact Gaussian log-likelihood of the measurements (prediction-error decomposition)
    of the filter started at the prior (X0, P0) at the first row, each update with the
    components present."""
    Q = q_of(theta)
    x = list(X0)
    P = [row[:] for row in P0]
    ll = 0.0
    k_prev = 0
    for k, z1, z2 in rows:
        for j in range(k_prev, k):
            u = inputs[j][1]
            x = [x[0] + T * x[1] + B[0] * u, A * x[1] + B[1] * u]
            a, b, d = P[0][0], P[0][1], P[1][1]
            # F P F^T + Q, F = [[1, T], [0, A]]
            n00 = a + 2 * T * b + T * T * d + Q[0][0]
            n01 = A * (b + T * d) + Q[0][1]
            n11 = A * A * d + Q[1][1]
            P = [[n00, n01], [n01, n11]]
        k_prev = k
        if z2 is None:
            s = P[0][0] + Rf[0]
            nu = z1 - x[0]
            ll += -0.5 * (math.log(2 * math.pi * s) + nu * nu / s)
            k0, k1 = P[0][0] / s, P[1][0] / s
            x = [x[0] + k0 * nu, x[1] + k1 * nu]
            P = [[P[0][0] - k0 * P[0][0], P[0][1] - k0 * P[0][1]],
                 [P[1][0] - k1 * P[0][0], P[1][1] - k1 * P[0][1]]]
        else:
            s00, s01, s11 = P[0][0] + Rf[0], P[0][1], P[1][1] + Rf[1]
            det = s00 * s11 - s01 * s01
            i00, i01, i11 = s11 / det, -s01 / det, s00 / det
            nu = [z1 - x[0], z2 - x[1]]
            ll += -0.5 * (math.log(4 * math.pi * math.pi * det)
                          + nu[0] * (i00 * nu[0] + i01 * nu[1]) + nu[1] * (i01 * nu[0] + i11 * nu[1]))
            # K = P S^-1 (H = I)
            K = [[P[0][0] * i00 + P[0][1] * i01, P[0][0] * i01 + P[0][1] * i11],
                 [P[1][0] * i00 + P[1][1] * i01, P[1][0] * i01 + P[1][1] * i11]]
            x = [x[0] + K[0][0] * nu[0] + K[0][1] * nu[1], x[1] + K[1][0] * nu[0] + K[1][1] * nu[1]]
            # (I - K) P
            P = [[P[0][0] - (K[0][0] * P[0][0] + K[0][1] * P[1][0]),
                  P[0][1] - (K[0][0] * P[0][1] + K[0][1] * P[1][1])],
                 [P[1][0] - (K[1][0] * P[0][0] + K[1][1] * P[1][0]),
                  P[1][1] - (K[1][0] * P[0][1] + K[1][1] * P[1][1])]]
        P[0][1] = P[1][0] = 0.5 * (P[0][1] + P[1][0])
    return ll


def nelder_mead(f, x0, step, iters=400, tol=1e-10):
    """Minimises f from x0 (two coordinates), the textbook simplex method."""
    pts = [list(x0), [x0[0] + step, x0[1]], [x0[0], x0[1] + step]]
    vals = [f(p) for p in pts]
    for _ in range(iters):
        order = sorted(range(3), key=lambda i: vals[i])
        pts, vals = [pts[i] for i in order], [vals[i] for i in order]
        if abs(vals[2] - vals[0]) < tol * (1 + abs(vals[0])):
            break
        c = [(pts[0][j] + pts[1][j]) / 2 for j in range(2)]
        xr = [c[j] + (c[j] - pts[2][j]) for j in range(2)]
        fr = f(xr)
        if fr < vals[0]:
            xe = [c[j] + 2 * (c[j] - pts[2][j]) for j in range(2)]
            fe = f(xe)
            pts[2], vals[2] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < vals[1]:
            pts[2], vals[2] = xr, fr
        else:
            xc = [c[j] + 0.5 * (pts[2][j] - c[j]) for j in range(2)]
            fc = f(xc)
            if fc < vals[2]:
                pts[2], vals[2] = xc, fc
            else:
                for i in (1, 2):
                    pts[i] = [pts[0][j] + 0.5 * (pts[i][j] - pts[0][j]) for j in range(2)]
                    vals[i] = f(pts[i])
    return pts[0]


def matrix(M):
    return "[" + ", ".join("[" + ", ".join(repr(v) for v in row) + "]" for row in M) + "]"


def write_files(work, rows, inputs):
    model = f"""# Written by montecarlo/tests/independent_recording.py: a model the project does not ship.
dt = {T!r}
duration = {T * EVERY * (EPOCHS - 1)!r}

[model]
states = ["p", "v"]
inputs = ["u"]
measurements = ["p", "v"]
parameters = ["q_v", "q_p"]
measure_every = {EVERY}
F = {matrix(F)}
B = [[{B[0]!r}], [{B[1]!r}]]
H = [[1, 0], [0, 1]]
Phi = [{matrix(PHI[0])}, {matrix(PHI[1])}]
R = [[{R[0]!r}, 0], [0, {R[1]!r}]]
x0 = [{X0[0]!r}, {X0[1]!r}]
P0 = {matrix(P0)}

[truth]
theta = [{THETA_TRUE[0]!r}, {THETA_TRUE[1]!r}]

[filter]
theta0 = [{THETA0[0]!r}, {THETA0[1]!r}]
estimator = "ml"
"""
    with open(os.path.join(work, "ou.toml"), "w") as f:
        f.write(model)
    with open(os.path.join(work, "measurements.csv"), "w") as f:
        f.write("t,p,v\n")
        for k, z1, z2 in rows:
            f.write(f"{k * T!r},{z1!r},{'' if z2 is None else repr(z2)}\n")
    with open(os.path.join(work, "inputs.csv"), "w") as f:
        f.write("t,u\n")
        for k, u in inputs:
            f.write(f"{k * T!r},{u!r}\n")


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


def main():
    cmkf, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    rows, inputs = simulate()
    write_files(work, rows, inputs)
    files = ["--scenario", os.path.join(work, "ou.toml"),
             "--measurements", os.path.join(work, "measurements.csv"),
             "--inputs", os.path.join(work, "inputs.csv")]
    failures = []
    est = os.path.join(work, "est")
    r = run([cmkf, "estimate", *files, "--out", est, "--quiet"])
    if r.returncode != 0:
        print(r.stdout, r.stderr)
        return 1
    j = json.load(open(os.path.join(est, "estimate.json")))
    theta, sd = j["theta"], j["theta_sd"]
    # The batch ML estimate in u = log theta, from theta0.
    best = nelder_mead(lambda u: -log_likelihood([math.exp(u[0]), math.exp(u[1])], rows, inputs),
                       [math.log(THETA0[0]), math.log(THETA0[1])], 0.3)
    batch = [math.exp(best[0]), math.exp(best[1])]
    for i, name in enumerate(j["parameters"]):
        d = abs(theta[i] - batch[i]) / sd[i]
        t = abs(theta[i] - THETA_TRUE[i]) / sd[i]
        print(f"{name}: cmkf ml {theta[i]:.6g} +- {sd[i]:.3g}, batch ML {batch[i]:.6g} "
              f"({d:.3f} sd apart), truth {THETA_TRUE[i]} ({t:.2f} sd)")
        if not d < 0.5:
            failures.append(f"{name}: {d:.3f} sd from the batch ML estimate (>= 0.5)")
        if not t < 4.0:
            failures.append(f"{name}: {t:.2f} sd from the truth (>= 4)")
    r = run([cmkf, "verify", est])
    ev = json.load(open(os.path.join(est, "evidence.json")))
    evaluated = [c for c in ev["tests"] if c["applicable"] and not c.get("not_verified", False)]
    print(f"verify (correct filter): exit {r.returncode}, {len(evaluated)} checks evaluated")
    if r.returncode != 0 or len(evaluated) < 10:
        failures.append(f"the correct filter: exit {r.returncode}, {len(evaluated)} checks "
                        f"evaluated: {r.stdout.strip()}")
    wrong = os.path.join(work, "est-r2")
    r = run([cmkf, "estimate", *files, "--set", f"filter.R=[[{2 * R[0]!r}, 0], [0, {2 * R[1]!r}]]",
             "--out", wrong, "--quiet"])
    r = run([cmkf, "verify", wrong])
    print(f"verify (R x 2): exit {r.returncode}")
    if r.returncode != 1:
        failures.append(f"R x 2 in the filter: exit {r.returncode} (expected 1, a failed "
                        f"verdict): {r.stdout.strip()}")
    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
