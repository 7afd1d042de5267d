/* The machine's limit for bench_kernel.py: the same RK4 and right-hand side (Eqs. 17-24 with
   the orbiter offset, the US76 cubic table of ln rho) in plain C, compiled -O2, one trajectory.
   Reads the case from stdin: 11 coefficients, t0, h, n, the 6 states, the table's h_min,
   h_max, inv_dh, dh, its row count and rows (4 numbers each); prints the final state and the
   wall time per step [ns]. Not part of tethersat: a yardstick only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double K[11], AP[4], *C;
static int NROWS;
#define AB (6378137.0 * 6356752.3)
#define B2 (6356752.3 * 6356752.3)
#define A2B2 (6378137.0 * 6378137.0 - B2)

static void deriv(double ct, double st, const double *s, double *d) {
    double dx = s[0] - K[7] * ct, dy = s[1] + K[7] * (2.0 * st);
    double l = sqrt(dx * dx + dy * dy + s[2] * s[2]), e = l - 1.0;
    double tl = K[1] * (e > 0.0 ? e : 0.0) / l, r = K[0] - s[0];
    double h = K[6] - AB / sqrt(B2 + A2B2 * (K[10] * (st * st))) - s[0] * K[5];
    double q = (h - AP[0]) * AP[2];
    int j = (int)q;
    if (j > NROWS - 1) j = NROWS - 1;
    double x = (q - j) * AP[3], *c = C + 4 * j;
    double rho = exp(((c[0] * x + c[1]) * x + c[2]) * x + c[3]);
    double wy = s[4] - r * K[8], wz = s[5] + r * K[9] * ct;
    double drag = rho * K[2] * sqrt(s[3] * s[3] + wy * wy + wz * wz);
    d[0] = s[3]; d[1] = s[4]; d[2] = s[5];
    d[3] = 2.0 * s[4] + 3.0 * s[0] - tl * dx - drag * s[3];
    d[4] = -2.0 * s[3] - tl * dy - drag * wy;
    d[5] = -s[2] - tl * s[2] - drag * wz;
}

int main(void) {
    double t0, h, s[6], a[6], b[6], c[6], d[6], tmp[6];
    long n;
    for (int i = 0; i < 11; i++) if (scanf("%lf", &K[i]) != 1) return 2;
    if (scanf("%lf %lf %ld", &t0, &h, &n) != 3) return 2;
    for (int i = 0; i < 6; i++) if (scanf("%lf", &s[i]) != 1) return 2;
    for (int i = 0; i < 4; i++) if (scanf("%lf", &AP[i]) != 1) return 2;
    if (scanf("%d", &NROWS) != 1) return 2;
    C = malloc(sizeof(double) * 4 * NROWS);
    for (int i = 0; i < 4 * NROWS; i++) if (scanf("%lf", &C[i]) != 1) return 2;
    struct timespec w0, w1;
    clock_gettime(CLOCK_MONOTONIC, &w0);
    double ch = cos(0.5 * h), sh = sin(0.5 * h), c1 = cos(h), s1 = sin(h);
    for (long k = 0; k < n; k++) {
        double t = t0 + k * h, ct = cos(t), st = sin(t);
        double cm = ct * ch - st * sh, sm = st * ch + ct * sh;
        deriv(ct, st, s, a);
        for (int i = 0; i < 6; i++) tmp[i] = s[i] + 0.5 * h * a[i];
        deriv(cm, sm, tmp, b);
        for (int i = 0; i < 6; i++) tmp[i] = s[i] + 0.5 * h * b[i];
        deriv(cm, sm, tmp, c);
        for (int i = 0; i < 6; i++) tmp[i] = s[i] + h * c[i];
        deriv(ct * c1 - st * s1, st * c1 + ct * s1, tmp, d);
        for (int i = 0; i < 6; i++) s[i] += h / 6.0 * (a[i] + 2.0 * (b[i] + c[i]) + d[i]);
    }
    clock_gettime(CLOCK_MONOTONIC, &w1);
    double ns = ((w1.tv_sec - w0.tv_sec) * 1e9 + (w1.tv_nsec - w0.tv_nsec)) / n;
    printf("%.17g %.17g %.17g %.17g %.17g %.17g %.3f\n", s[0], s[1], s[2], s[3], s[4], s[5], ns);
    return 0;
}
