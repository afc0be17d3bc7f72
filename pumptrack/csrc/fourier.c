/* The jet of a sampled closed track: c(s), a rider vector v(s) and a surface-normal vector
 * w(s) as fitted Fourier series of period L, differentiated term by term (exact derivatives of
 * the fit, of every order), and n = v/|v|, nu = w/|w| by the generated pt_normalise_jet.
 *
 * data = (L, K, then for each of the nine series cx, cy, cz, vx, vy, vz, wx, wy, wz: a_0,
 * a_1..a_K, b_1..b_K), f(s) = a_0 + sum_k a_k cos(k w s) + b_k sin(k w s), w = 2 pi / L. */
#include <math.h>

#include "pumptrack_api.h"
#include "pumptrack_layout.h"
#include "pumptrack_model.h"

#define N_SERIES 9
#define RESEED 16

void pt_jet_fourier(int order, double s, const double *data, double *jet)
{
    const double period = data[0], omega = 2.0 * M_PI / period;
    const int with_normal = order & PT_JET_WITH_NORMAL;
    const long K = (long)data[1];
    const double *coef = data + 2;
    double v[3 * (PT_JET_ORDER + 1)], w[3 * (PT_JET_ORDER + 1)];
    double unit[3 * (PT_JET_ORDER + 1)], normal[3 * (PT_JET_ORDER + 1)];
    double d[PT_JET_ORDER + 1][N_SERIES] = {{0}};
    order &= PT_JET_WITH_NORMAL - 1;
    if (order < 1) order = 1;
    if (order > PT_JET_ORDER) order = PT_JET_ORDER;
    /* the normal's series only when asked for */
    const int series = with_normal ? N_SERIES : N_SERIES - 3;
    /* cos(k w s), sin(k w s) by rotation from cos(w s), sin(w s), restarted from the library's
     * cos and sin every RESEED harmonics: two trig calls per RESEED harmonics instead of two
     * per harmonic, the rotation's rounding bounded by RESEED ulps */
    const double c1 = cos(omega * s), s1 = sin(omega * s);
    double ck = 1.0, sk = 0.0;
    for (int f = 0; f < series; ++f) d[0][f] = coef[f * (2 * K + 1)];
    for (long k = 1; k <= K; ++k) {
        const double kw = (double)k * omega;
        if ((k - 1) % RESEED == 0) {
            ck = cos(kw * s), sk = sin(kw * s);
        } else {
            const double c = ck * c1 - sk * s1;
            sk = sk * c1 + ck * s1, ck = c;
        }
        for (int f = 0; f < series; ++f) {
            const double a = coef[f * (2 * K + 1) + k], b = coef[f * (2 * K + 1) + K + k];
            /* derivative j of a cos + b sin: cycles through (c, s) -> (-s, c) times kw */
            double re = a * ck + b * sk, im = b * ck - a * sk, scale = 1.0;
            for (int j = 0; j <= PT_JET_ORDER; ++j) {
                d[j][f] += scale * re;
                const double next = im;
                im = -re, re = next, scale *= kw;
            }
        }
    }
    for (int j = 0; j <= PT_JET_ORDER; ++j)
        for (int i = 0; i < 3; ++i) {
            if (j <= order) jet[3 * j + i] = d[j][i];
            v[3 * j + i] = d[j][3 + i];
            w[3 * j + i] = d[j][6 + i];
        }
    pt_normalise_jet(v, unit);
    if (with_normal) pt_normalise_jet(w, normal);
    for (int j = 0; j <= order; ++j)
        for (int i = 0; i < 3; ++i) {
            jet[PT_N_JET_C + 3 * j + i] = unit[3 * j + i];
            if (with_normal && j <= PT_NU_ORDER) jet[PT_JET_NU + 3 * j + i] = normal[3 * j + i];
        }
}
