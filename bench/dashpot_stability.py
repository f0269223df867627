#!/usr/bin/env python3
"""Stability limit of one linear spring-dashpot contact under our velocity Verlet, with the
dashpot seeing the half-step velocity (contact.dashpot_velocity = half_step) or the predicted one
(v(n+1/2) + dt/2 a(n), `predicted`). One grain of unit mass on a spring k = w0^2 with damping
ratio zeta set from e_n as the engine does; the time step is raised in steps of 0.001 / w0 until the
step's linear map (on x, v, a) has a spectral radius above 1. Prints the limit in units of the pair's t_c.

  python3 bench/dashpot_stability.py [e_n ...]      (default: 0.9 0.5 0.1)

A bed, where a grain has several contacts at once, becomes unstable sooner than one contact; the
ratio of the two columns is what the predicted choice costs in stable range.
"""
import math
import sys


def step_matrix(zeta, w0dt, predicted):
    """The step as a linear map of (x, v, a), columns = images of the unit vectors."""
    k, c, h, dt = 1.0, 2.0 * zeta, 0.5 * w0dt, w0dt
    cols = []
    for x, v, a in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        vh = v + h * a
        x1 = x + dt * vh
        vd = vh + h * a if predicted else vh
        a1 = -k * x1 - c * vd
        cols.append((x1, vh + h * a1, a1))
    return [[cols[j][i] for j in range(3)] for i in range(3)]


def spectral_radius(m, squarings=40):
    """||M^N||^(1/N) for N = 2^squarings, by repeated squaring with renormalisation."""
    log_scale, n = 0.0, 1
    for _ in range(squarings):
        m = [[sum(m[i][k] * m[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
        log_scale *= 2.0
        n *= 2
        norm = max(abs(v) for row in m for v in row)
        if norm == 0.0:
            return 0.0
        m = [[v / norm for v in row] for row in m]
        log_scale += math.log(norm)
    return math.exp(log_scale / n)


def grows(zeta, w0dt, predicted):
    return spectral_radius(step_matrix(zeta, w0dt, predicted)) > 1.0 + 1e-9


def limit(zeta, predicted):
    w0dt = 0.001
    while w0dt < 3.0 and not grows(zeta, w0dt, predicted):
        w0dt += 0.001
    return w0dt


def main():
    es = [float(a) for a in sys.argv[1:]] or [0.9, 0.5, 0.1]
    print("| e_n | zeta | half_step: unstable from | predicted: unstable from | ratio |")
    print("|---|---|---|---|---|")
    for e in es:
        zeta = -math.log(e) / math.sqrt(math.pi ** 2 + math.log(e) ** 2)
        tc = math.pi / math.sqrt(1.0 - zeta * zeta)  # w0 t_c
        lh, lp = limit(zeta, False) / tc, limit(zeta, True) / tc
        print("| %.2f | %.3f | %.3f t_c | %.3f t_c | %.2f |" % (e, zeta, lh, lp, lp / lh))


if __name__ == "__main__":
    main()
