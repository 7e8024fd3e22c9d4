/* SPDX-License-Identifier: BSD-3-Clause */
/* sim_baseline.c: the hybrid closed loop of tests/bench/baselines.py's
 * float_simulate written plainly in C, the strongest baseline of the simulator
 * benchmark (tests/bench/bench_sim.py loads it with ctypes): plant of eqs. 1
 * and 8 (m + me, b + be, ke) with Karnopp stick-slip friction c, its 2x2 flow
 * in closed form from the eigenvalues (complex.h; distinct roots, ke > 0), the
 * velocity zero located by bisection to 1e-15 s, floor quantizer delta, force
 * law of eqs. 2-4 (second back-difference over T^2, n first-order sections,
 * times M, clipped at F_max), ZOH, F_act = -F, a linear chirp force. Compiled
 * with the build's CFLAGS, independent of the library. No allocation. */
#include <complex.h>
#include <math.h>
#include <stddef.h>

typedef struct flow2 { double complex l1, l2; double A10, A11, ke; } flow2;
typedef struct mat2 { double p00, p01, p10, p11; } mat2;

static mat2 expm2(const flow2 *s, double t)
{
    double complex e1 = cexp(s->l1 * t), e2 = cexp(s->l2 * t), d = s->l1 - s->l2;
    mat2 r;
    r.p00 = creal((e1 * (0.0 - s->l2) - e2 * (0.0 - s->l1)) / d);
    r.p01 = creal((e1 - e2) / d);
    r.p10 = creal((e1 - e2) * s->A10 / d);
    r.p11 = creal((e1 * (s->A11 - s->l2) - e2 * (s->A11 - s->l1)) / d);
    return r;
}

static void apply(const flow2 *s, const mat2 *P, double *x, double *v, double u)
{
    double xe = u / s->ke, dx = *x - xe, v0 = *v;
    *x = xe + P->p00 * dx + P->p01 * v0;
    *v = P->p10 * dx + P->p11 * v0;
}

/* xs[k] = x at sample k, for N samples; 0 on success, -1 on bad parameters */
int mw_bench_sim_baseline(double amp, double f_start, double f_end, double exc_dur,
                          double m, double b, double c, double delta, double me, double be, double ke,
                          double M, int n, double f0, double T, double F_max, double *xs, size_t N)
{
    const double mt = m + me, bt = b + be;
    double complex disc;
    flow2 s;
    mat2 PT;
    double a, x = 0.0, v = 0.0, y[16], h1 = 0.0, h2 = 0.0;
    size_t k;
    int i, primed = 0;
    if (ke <= 0.0 || n < 0 || n > 16)
        return -1;
    disc = csqrt(bt * bt - 4.0 * mt * ke + 0.0 * I);
    s.l1 = (-bt + disc) / (2.0 * mt);
    s.l2 = (-bt - disc) / (2.0 * mt);
    s.A10 = -ke / mt;
    s.A11 = -bt / mt;
    s.ke = ke;
    PT = expm2(&s, T);
    a = exp(-2.0 * 3.14159265358979323846 * f0 * T);
    for (i = 0; i < n; i++)
        y[i] = 0.0;
    for (k = 0; k < N; k++) {
        double t = (double)k * T, F_e = 0.0, xq, u, Fa, F, rem = T;
        if (t < exc_dur)
            F_e = amp * sin(2.0 * 3.14159265358979323846 * t
                            * (f_start + 0.5 * (f_end - f_start) * t / exc_dur));
        xq = delta * floor(x / delta);
        if (!primed) {
            h1 = h2 = xq;
            primed = 1;
        }
        u = (xq - 2.0 * h1 + h2) / (T * T);
        h2 = h1;
        h1 = xq;
        for (i = 0; i < n; i++) {
            y[i] = a * y[i] + (1.0 - a) * u;
            u = y[i];
        }
        Fa = M * u;
        Fa = -(Fa < -F_max ? -F_max : (Fa > F_max ? F_max : Fa));
        F = Fa + F_e;
        xs[k] = x;
        while (rem > 0.0) {
            double sg, uu, x1 = x, v1 = v;
            if (v == 0.0) {
                double Fn = F - ke * x;
                if (fabs(Fn) <= c)
                    break;
                sg = copysign(1.0, Fn);
            } else {
                sg = copysign(1.0, v);
            }
            uu = F - sg * c;
            if (rem == T) {
                apply(&s, &PT, &x1, &v1, uu);
            } else {
                mat2 P = expm2(&s, rem);
                apply(&s, &P, &x1, &v1, uu);
            }
            if (v1 * sg > 0.0 || v == 0.0) {
                x = x1;
                v = v1;
                break;
            }
            {   /* the velocity zero in (0, rem): bisection to 1e-15 s */
                double lo = 0.0, hi = rem, flo = v;
                mat2 P;
                while (hi - lo > 1e-15) {
                    double mid = 0.5 * (lo + hi), xm = x, vm = v;
                    P = expm2(&s, mid);
                    apply(&s, &P, &xm, &vm, uu);
                    if ((vm > 0.0) == (flo > 0.0))
                        lo = mid;
                    else
                        hi = mid;
                }
                P = expm2(&s, 0.5 * (lo + hi));
                apply(&s, &P, &x, &v, uu);
                v = 0.0;
                rem -= 0.5 * (lo + hi);
            }
        }
    }
    return 0;
}
