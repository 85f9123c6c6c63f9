#!/usr/bin/env python3
"""CasADi peer of pkm's fused H4 control step (issue 12), for bench/benches/control_step.rs.

Writes bench/casadi/generated/h4_step.c (git-ignored; bench/build.rs compiles it with the
system C compiler when it is present). Not needed by CI. Requires `pip install casadi`.

The same step as `ParallelRobot::control_step` of `pkm::robots::h4` (robots/h4.robot,
docs/h4.md), from the same model written out here with CasADi's SX:

    q = IKM(x_d)            closed form per chain, branch "+"
    r = ratio * h(x_d, q)   h = theta, ratio 4
    e = M+ [q - q_meas; (r - r_meas) / ratio],  M = [I; H], H = dh/dx J + dh/dq, J = J_x^-1 J_q
    M+ = (M^T W M)^-1 M^T W, W = diag(1, 1, 1, 1, w), w = 1

with f_i = |A_i - B_i|^2 - L_i^2, J_x = df/dx, J_q = -df/dq (CasADi's symbolic jacobian, with
its own common-subexpression elimination). Three variants:

    h4_step_full        J = solve(J_x, J_q), M+ by solve() (CasADi's symbolic solve)
    h4_step_transposed  j = J_q^T solve(J_x^T, dh/dx^T) + dh/dq^T, the rank-one closed form
    h4_step_minor       J and (M^T W M)^-1 by inv_minor (explicit inverse by minors)

No singularity check in any of them (CasADi has none): the Rust bench asserts that they agree
with pkm before timing.

Usage: python3 bench/casadi/gen_h4_step.py
"""
import os

import casadi as ca

DEG = 3.141592653589793 / 180.0
ALPHA = [0.0, 180.0 * DEG, 270.0 * DEG, 270.0 * DEG]
S = [0.0, 0.0, 0.060, -0.060]
R = [0.260, 0.260, 0.200, 0.200]
ARM, FOREARM, D, H = 0.300, 0.550, 0.050, 0.060
RATIO, WEIGHT = 4.0, 1.0


def chain_points(i, x, q):
    """(A_i, B_i, P_i, a_i) of chain i (0-based) at pose x and joint q."""
    a = ca.vertcat(ca.cos(ALPHA[i]), ca.sin(ALPHA[i]), 0.0)
    u = ca.vertcat(-ca.sin(ALPHA[i]), ca.cos(ALPHA[i]), 0.0)  # ez x a
    p = R[i] * a + S[i] * u
    b = p + ARM * (ca.cos(q) * a - ca.sin(q) * ca.vertcat(0.0, 0.0, 1.0))
    side = 1.0 if i in (0, 2) else -1.0  # chains 1, 3 on C1, chains 2, 4 on C2
    c = ca.vertcat(x[0], x[1], x[2]) + side * H * ca.vertcat(ca.cos(x[3]), ca.sin(x[3]), 0.0)
    return c + D * a, b, p, a


def constraints(x, q):
    out = []
    for i in range(4):
        a_pt, b_pt, _, _ = chain_points(i, x, q[i])
        out.append(ca.sumsqr(a_pt - b_pt) - FOREARM**2)
    return ca.vertcat(*out)


def ikm(x):
    """Each chain: (2 l w.a) cos q - (2 l w_z) sin q = |w|^2 + l^2 - L^2, w = A - P."""
    qs = []
    for i in range(4):
        a_pt, _, p, a = chain_points(i, x, 0.0)
        w = a_pt - p
        ac = 2.0 * ARM * ca.dot(w, a)
        bs = -2.0 * ARM * w[2]
        c = ca.sumsqr(w) + ARM**2 - FOREARM**2
        s = ca.sqrt(ac * ac + bs * bs - c * c)
        qs.append(ca.atan2(bs * c - ac * s, ac * c + bs * s))
    return ca.vertcat(*qs)


def step(variant):
    x = ca.SX.sym("x", 4)
    q_meas = ca.SX.sym("q_meas", 4)
    r_meas = ca.SX.sym("r_meas", 1)
    q = ikm(x)
    qs = ca.SX.sym("qs", 4)
    f = constraints(x, qs)
    jx = ca.substitute(ca.jacobian(f, x), qs, q)
    jq = ca.substitute(-ca.jacobian(f, qs), qs, q)
    h = x[3]
    hx = ca.jacobian(h, x)  # 1 x 4
    hq = ca.SX.zeros(1, 4)
    r = RATIO * h
    eq = q - q_meas
    er = (r - r_meas) / RATIO
    if variant == "transposed":
        y = ca.solve(jx.T, hx.T)
        j = jq.T @ y + hq.T
        d = 1.0 + WEIGHT * ca.dot(j, j)
        e = eq + j * (WEIGHT * (er - ca.dot(j, eq)) / d)
    else:
        inv = ca.inv_minor if variant == "minor" else None
        jmat = inv(jx) @ jq if inv else ca.solve(jx, jq)
        hmat = hx @ jmat + hq
        m = ca.vertcat(ca.SX.eye(4), hmat)
        w = ca.diag(ca.vertcat(1.0, 1.0, 1.0, 1.0, WEIGHT))
        normal = m.T @ w @ m
        mp = inv(normal) @ (m.T @ w) if inv else ca.solve(normal, m.T @ w)
        e = mp @ ca.vertcat(eq, er)
    return ca.Function(f"h4_step_{variant}", [x, q_meas, r_meas], [q, r, e])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = os.path.join(here, "generated")
    os.makedirs(out, exist_ok=True)
    gen = ca.CodeGenerator("h4_step.c", {"with_header": False})
    for variant in ("full", "transposed", "minor"):
        gen.add(step(variant))
    gen.generate(out + os.sep)
    print(f"wrote {os.path.join(out, 'h4_step.c')}")


if __name__ == "__main__":
    main()
