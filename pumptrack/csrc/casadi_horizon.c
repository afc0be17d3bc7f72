/* CasADi external functions for a whole shooting horizon: N RK4 steps in one native call.
 *
 *   pt_rk4_horizon(X[4 x N], U[1 x N], c) -> Y[4 x N],  Y[:, k] = RK4 step of (X[:, k], U[k])
 *   pt_rk4_horizon_dt(X[4 x N], U[1 x N], H[1 x N], c) -> Y[4 x N],  step H[k] on interval k,
 *                                                      differentiated in H too (free time)
 *   c = (p, h, geometry id, N), as laid out in generated/pumptrack_layout.h (h unused by _dt)
 * with jac_, adj1_ and jac_adj1_ levels (CasADi's naming and block conventions, as in
 * casadi_external.c): the constraint Jacobian and the Lagrangian Hessian of a multiple-shooting
 * NLP then cost one call each, with no per-interval work left to CasADi's virtual machine. All
 * derivative blocks are block diagonal (one block per interval). Levels called at the point
 * just evaluated read its steps from the memo of csrc/horizon_memo.c.
 *
 * Sparsity patterns depend on N, which CasADi reads before any evaluation: pt_set_horizon(N)
 * chooses the N that the next casadi.external() of these functions sees (pumptrack holds a
 * lock around that; casadi_model.py). Evaluation takes N from c[PT_C_N].
 */
#include <stdlib.h>
#include <string.h>

#include "casadi_blocks.h"
#include "horizon_memo.h"
#include "pumptrack_api.h"
#include "pumptrack_layout.h"

typedef long long int casadi_int;
typedef double casadi_real;

#define NX PT_NX
#define ND PT_NZ_DT
#define NC PT_N_C_HORIZON
#define EXPORT __attribute__((visibility("default")))
#define MAX_IN 10  /* jac_adj1 of the _dt horizon: 4 inputs, out_Y, adj_Y, 4 nominal outputs */
#define MAX_OUT 24 /* its blocks: 4 outputs x 6 inputs */

enum { F_LEVEL, JAC, ADJ1, JAC_ADJ1, N_LEVELS };
enum { FIXED, FREE, N_KINDS }; /* pt_rk4_horizon, pt_rk4_horizon_dt */
static const pt_signature *const SIG[N_KINDS] = {&PT_SIG_STEP, &PT_SIG_STEP_DT};

/* Inputs and outputs of each level, for m differentiated inputs (CasADi's conventions). */
static int n_in(int level, int m)
{
    const int n[N_LEVELS] = {m + 1, m + 2, m + 3, 2 * m + 4};
    return n[level];
}

static int n_out(int level, int m)
{
    const int n[N_LEVELS] = {1, m + 1, m + 1, (m + 1) * (m + 3)};
    return n[level];
}

/* Patterns for one horizon length, built on first use and kept for the process. */
typedef struct pt_patterns {
    long n;
    casadi_int *in[N_KINDS][N_LEVELS][MAX_IN], *out[N_KINDS][N_LEVELS][MAX_OUT];
    struct pt_patterns *next;
} pt_patterns;

static pt_patterns *patterns_list;
static pt_patterns *current;

static casadi_int *sp_dense(casadi_int nr, casadi_int nc)
{
    casadi_int *sp = calloc(3, sizeof *sp);
    if (sp) sp[0] = nr, sp[1] = nc, sp[2] = 1;
    return sp;
}

static casadi_int *sp_empty(casadi_int nr, casadi_int nc)
{
    casadi_int *sp = calloc((size_t)(2 + nc + 1), sizeof *sp); /* all column offsets 0 */
    if (sp) sp[0] = nr, sp[1] = nc;
    return sp;
}

/* n dense blocks of br x bc on the diagonal of an (n br) x (n bc) matrix. */
static casadi_int *sp_blocks(long n, int br, int bc)
{
    const casadi_int nc = (casadi_int)n * bc, nnz = (casadi_int)n * br * bc;
    casadi_int *sp = calloc((size_t)(2 + nc + 1 + nnz), sizeof *sp);
    if (!sp) return 0;
    sp[0] = (casadi_int)n * br, sp[1] = nc;
    casadi_int *colind = sp + 2, *row = sp + 3 + nc;
    for (casadi_int col = 0; col < nc; ++col) {
        const casadi_int k = col / bc;
        colind[col] = col * br;
        for (int i = 0; i < br; ++i) row[col * br + i] = k * br + i;
    }
    colind[nc] = nnz;
    return sp;
}

/* The patterns of one kind of horizon external over n intervals. */
static void build_kind(long n, const pt_signature *s, casadi_int *(*in)[MAX_IN],
                       casadi_int *(*out)[MAX_OUT])
{
    const int m = s->n;
    const casadi_int nx = NX * (casadi_int)n;
    for (int L = 0; L < N_LEVELS; ++L) { /* inputs: the parts, c, then by level */
        for (int g = 0; g < m; ++g) in[L][g] = sp_dense(s->size[g], n);
        in[L][m] = sp_dense(NC, 1);
    }
    in[JAC][m + 1] = sp_empty(NX, n);
    in[ADJ1][m + 1] = sp_empty(NX, n), in[ADJ1][m + 2] = sp_dense(NX, n);
    in[JAC_ADJ1][m + 1] = sp_empty(NX, n), in[JAC_ADJ1][m + 2] = sp_dense(NX, n);
    for (int g = 0; g < m; ++g) in[JAC_ADJ1][m + 3 + g] = sp_empty(s->size[g], n);
    in[JAC_ADJ1][2 * m + 3] = sp_empty(NC, 1);
    out[F_LEVEL][0] = sp_dense(NX, n);
    for (int g = 0; g < m; ++g) {
        out[JAC][g] = sp_blocks(n, NX, s->size[g]);
        out[ADJ1][g] = sp_dense(s->size[g], n);
    }
    out[JAC][m] = sp_empty(nx, NC);
    out[ADJ1][m] = sp_empty(NC, 1);
    /* jac_adj1: d{adj_parts, adj_c} / d{parts, c, out_Y, adj_Y} */
    const int cols = m + 3;
    for (int a = 0; a <= m; ++a) {
        const casadi_int rows = a < m ? (casadi_int)s->size[a] * n : NC;
        for (int b = 0; b < cols; ++b) {
            casadi_int **o = &out[JAC_ADJ1][a * cols + b];
            const casadi_int width = b < m ? (casadi_int)s->size[b] * n : b == m ? NC : nx;
            if (a < m && b < m) *o = sp_blocks(n, s->size[a], s->size[b]);
            else if (a < m && b == m + 2) *o = sp_blocks(n, s->size[a], NX);
            else *o = sp_empty(rows, width);
        }
    }
}

static pt_patterns *build(long n)
{
    pt_patterns *P = calloc(1, sizeof *P);
    if (!P) return 0;
    P->n = n;
    for (int K = 0; K < N_KINDS; ++K) {
        const int m = SIG[K]->n;
        build_kind(n, SIG[K], P->in[K], P->out[K]);
        for (int L = 0; L < N_LEVELS; ++L) {
            for (int i = 0; i < n_in(L, m); ++i)
                if (!P->in[K][L][i]) return 0;
            for (int i = 0; i < n_out(L, m); ++i)
                if (!P->out[K][L][i]) return 0;
        }
    }
    return P;
}

int pt_set_horizon(long n)
{
    if (n <= 0) return -1;
    for (pt_patterns *P = patterns_list; P; P = P->next)
        if (P->n == n) return current = P, 0;
    pt_patterns *P = build(n);
    if (!P) return -1;
    P->next = patterns_list;
    patterns_list = current = P;
    return 0;
}

/* ------------------------------------------------------------------ evaluation */

/* The point of a horizon call: its differentiated inputs and c. */
static pt_point point_of(int kind, const casadi_real **arg)
{
    const pt_signature *s = SIG[kind];
    pt_point p = {.n_parts = s->n, .c = arg[s->n], .nc = NC};
    for (int g = 0; g < s->n; ++g) p.part[g] = arg[g], p.size[g] = s->size[g];
    return p;
}

/* RK4 step k of the point to `order` into y, J, H. */
static void step(int kind, int order, long k, const casadi_real **arg, double *y, double *J,
                 double *H)
{
    const casadi_real *c = arg[SIG[kind]->n];
    const double *x = arg[0] + NX * k, u = arg[1] ? arg[1][k] : 0.0;
    const int id = (int)c[PT_C_GEOMETRY];
    if (kind == FIXED) pt_rk4_step(order, x, u, id, c, c[PT_C_H], y, J, H);
    else pt_rk4_step_dt(order, x, u, id, c, arg[2] ? arg[2][k] : 0.0, y, J, H);
}

/* One level at a point: F the values, JAC and ADJ1 the first derivatives, JAC_ADJ1 the
 * second. The steps come from the memo when an earlier level at this iterate computed them to
 * the same order (the constraint Jacobian's function evaluates F before JAC, the Lagrangian
 * Hessian's ADJ1 before JAC_ADJ1). */
static int eval(int kind, int level, const casadi_real **arg, casadi_real **res)
{
    const pt_signature *s = SIG[kind];
    const int m = s->n;
    const casadi_real *c = arg[m];
    if (!arg[0] || !c) return 1;
    const long n = (long)c[PT_C_N];
    if (n <= 0) return 1;
    const int order = level == F_LEVEL ? 0 : level == JAC_ADJ1 ? 2 : 1;
    const pt_point point = point_of(kind, arg);
    pt_steps *memo = pt_memo_at(kind, n, &point);
    const int held = memo && memo->has[order];
    double y1[NX], J1[NX * ND], H1[NX * ND * ND]; /* one step outside the memo */
    for (long k = 0; k < n; ++k) {
        double *y = memo && order == 0 ? memo->y + NX * k : y1;
        double *J = !memo || order == 0 ? J1
                    : (order == 1 ? memo->J1 : memo->J2) + NX * ND * k;
        double *H = memo && order == 2 ? memo->H + NX * ND * ND * k : H1;
        if (!held) step(kind, order, k, arg, y, J, H);
        const double *lam = (level >= ADJ1 && arg[m + 2]) ? arg[m + 2] + NX * k : 0;
        if (level == F_LEVEL) {
            if (res[0]) memcpy(res[0] + NX * k, y, NX * sizeof(double));
        } else if (level == JAC) {
            pt_write_jac(s, NX, k, J, res);
        } else if (level == ADJ1) {
            pt_write_adj1(s, NX, k, J, lam, res);
        } else {
            pt_write_jac_adj1(s, NX, k, J, H, lam, res);
        }
    }
    if (memo) memo->has[order] = 1;
    return 0;
}

/* ------------------------------------------------------------------ exported symbols */

static const casadi_int *sparsity(int kind, int level, casadi_int i, int is_in)
{
    const int m = SIG[kind]->n;
    if (!current || i < 0 || i >= (is_in ? n_in(level, m) : n_out(level, m))) return 0;
    return is_in ? current->in[kind][level][i] : current->out[kind][level][i];
}

static int work(int kind, int level, casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw,
                casadi_int *sz_w)
{
    if (sz_arg) *sz_arg = n_in(level, SIG[kind]->n);
    if (sz_res) *sz_res = n_out(level, SIG[kind]->n);
    if (sz_iw) *sz_iw = 0;
    if (sz_w) *sz_w = 0;
    return 0;
}

#define PT_LEVEL(SYM, KIND, LEVEL)                                                            \
    EXPORT int SYM(const casadi_real **arg, casadi_real **res, casadi_int *iw,               \
                   casadi_real *w, int mem)                                                   \
    {                                                                                         \
        (void)iw, (void)w, (void)mem;                                                         \
        return eval(KIND, LEVEL, arg, res);                                                   \
    }                                                                                         \
    EXPORT casadi_int SYM##_n_in(void) { return n_in(LEVEL, SIG[KIND]->n); }                  \
    EXPORT casadi_int SYM##_n_out(void) { return n_out(LEVEL, SIG[KIND]->n); }                \
    EXPORT const casadi_int *SYM##_sparsity_in(casadi_int i)                                  \
    {                                                                                         \
        return sparsity(KIND, LEVEL, i, 1);                                                   \
    }                                                                                         \
    EXPORT const casadi_int *SYM##_sparsity_out(casadi_int i)                                 \
    {                                                                                         \
        return sparsity(KIND, LEVEL, i, 0);                                                   \
    }                                                                                         \
    EXPORT int SYM##_work(casadi_int *a, casadi_int *r, casadi_int *iw, casadi_int *w)        \
    {                                                                                         \
        return work(KIND, LEVEL, a, r, iw, w);                                                \
    }

#define PT_HORIZON(NAME, KIND)                                                                \
    PT_LEVEL(NAME, KIND, F_LEVEL)                                                             \
    PT_LEVEL(jac_##NAME, KIND, JAC)                                                           \
    PT_LEVEL(adj1_##NAME, KIND, ADJ1)                                                         \
    PT_LEVEL(jac_adj1_##NAME, KIND, JAC_ADJ1)                                                 \
    EXPORT int NAME##_diff_in(casadi_int i) { return i != SIG[KIND]->n; }                     \
    EXPORT int NAME##_diff_out(casadi_int i) { return i == 0; }

PT_HORIZON(pt_rk4_horizon, FIXED)
PT_HORIZON(pt_rk4_horizon_dt, FREE)
