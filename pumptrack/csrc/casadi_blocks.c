/* Derivative blocks for the CasADi interfaces; see casadi_blocks.h. */
#include "casadi_blocks.h"

#define NX PT_NX

const pt_signature PT_SIG_STEP = {2, {NX, 1, 0}, {0, NX, 0}, PT_NZ};
const pt_signature PT_SIG_STEP_DT = {3, {NX, 1, 1}, {0, NX, NX + 1}, PT_NZ_DT};

void pt_write_jac(const pt_signature *s, int ny, long k, const double *J, double **res)
{
    for (int g = 0; g < s->n; ++g) {
        if (!res[g]) continue;
        const int m = s->size[g];
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < ny; ++i)
                res[g][ny * m * k + ny * j + i] = J[s->nd * i + s->first[g] + j];
    }
}

void pt_write_jac_jac(const pt_signature *s, int ny, const double *H, double **res)
{
    const int nd = s->nd, n_in = s->n + 2; /* jac_F's inputs: the parts, c, out_y */
    for (int o = 0; o < s->n; ++o)
        for (int g = 0; g < s->n; ++g) {
            double *r = res[o * n_in + g];
            if (!r) continue;
            const int mo = s->size[o], mg = s->size[g], rows = ny * mo;
            for (int j = 0; j < mo; ++j)
                for (int i = 0; i < ny; ++i)
                    for (int c = 0; c < mg; ++c)
                        r[(i + ny * j) + rows * c] =
                            H[(nd * i + s->first[o] + j) * nd + s->first[g] + c];
        }
}

void pt_write_adj1(const pt_signature *s, int ny, long k, const double *J, const double *lam,
                   double **res)
{
    for (int g = 0; g < s->n; ++g) {
        if (!res[g]) continue;
        for (int j = 0; j < s->size[g]; ++j) {
            double v = 0.0;
            for (int i = 0; lam && i < ny; ++i) v += J[s->nd * i + s->first[g] + j] * lam[i];
            res[g][s->size[g] * k + j] = v;
        }
    }
}

void pt_write_jac_adj1(const pt_signature *s, int ny, long k, const double *J, const double *H,
                       const double *lam, double **res)
{
    const int nd = s->nd, n_in = s->n + 3; /* adj1_F's inputs: the parts, c, out_y, adj_y */
    for (int a = 0; a < s->n; ++a) {
        const int ma = s->size[a];
        for (int b = 0; b < s->n; ++b) {
            double *r = res[a * n_in + b];
            if (!r) continue;
            const int mb = s->size[b];
            for (int jb = 0; jb < mb; ++jb)
                for (int ja = 0; ja < ma; ++ja) {
                    const int za = s->first[a] + ja, zb = s->first[b] + jb;
                    double v = 0.0;
                    for (int i = 0; lam && i < ny; ++i) v += lam[i] * H[(nd * i + za) * nd + zb];
                    r[ma * mb * k + ma * jb + ja] = v;
                }
        }
        double *r = res[a * n_in + s->n + 2];
        for (int i = 0; r && i < ny; ++i)
            for (int ja = 0; ja < ma; ++ja)
                r[ma * ny * k + ma * i + ja] = J[nd * i + s->first[a] + ja];
    }
}
