/* CasADi external-function interface (casadi.external(name, library)) to the model.
 *
 * Two functions, each with its first and second derivatives, so that IPOPT's exact Hessian
 * runs entirely on this code:
 *   pt_ode(x[4], u, p[6])         -> xdot[4]   continuous dynamics x' = f(x, u; p)
 *   pt_rk4(x[4], u, c[7])         -> x_next[4] one RK4 step, c = (p[6], h)
 * plus jac_<name> and jac_jac_<name> in CasADi's full-Jacobian convention: jac_F takes
 * (inputs..., nominal outputs...) and returns one block per (output, input) pair,
 * output-major, block (o, i) of shape numel(o) x numel(i); jac_jac_F is the same rule applied
 * to jac_F. Blocks are dense column-major; a block with respect to a nominal output is
 * structurally empty, as in CasADi's own generated code.
 *
 * The third input (parameters, step) is constant data: <name>_diff_in says it is not
 * differentiable and its derivative blocks are structurally empty. pumptrack always feeds it
 * numeric constants (pumptrack/casadi_model.py).
 */
#include <string.h>

#include "pumptrack_api.h"
#include "pumptrack_model.h"

typedef long long int casadi_int;
typedef double casadi_real;

#define NX 4
#define NZ 5
#define EXPORT __attribute__((visibility("default")))

/* y = F(x, u, c) and, by order, J = dy/dz (4x5 row-major), H = d2y/dz2 (4x5x5), z = (x, u). */
typedef void (*pt_eval_fn)(int order, const double *x, double u, const double *c, double *y,
                           double *J, double *H);

static void ode_eval(int order, const double *x, double u, const double *c, double *y,
                     double *J, double *H)
{
    double z[NZ] = {x[0], x[1], x[2], x[3], u};
    double o[PT_N_OUT_rhs_jac > PT_N_OUT_phidd_hess ? PT_N_OUT_rhs_jac : PT_N_OUT_phidd_hess];
    if (order == 0) {
        pt_rhs(z, c, y);
        return;
    }
    if (order == 1) {
        pt_rhs_jac(z, c, o);
        memcpy(y, o, NX * sizeof(double));
        memcpy(J, o + NX, NX * NZ * sizeof(double));
        return;
    }
    pt_phidd_hess(z, c, o); /* only row 1 (phi'') of f is nonlinear */
    memset(H, 0, NX * NZ * NZ * sizeof(double));
    for (int i = 0, n = 0; i < NZ; ++i)
        for (int j = 0; j <= i; ++j, ++n)
            H[NZ * NZ + NZ * i + j] = H[NZ * NZ + NZ * j + i] = o[1 + NZ + n];
}

static void rk4_eval(int order, const double *x, double u, const double *c, double *y,
                     double *J, double *H)
{
    pt_rk4_step(order, x, u, c, c[6], y, J, H);
}

/* Sparsity {nrow, ncol, colind[ncol + 1], row[nnz]}; {nrow, ncol, 1} is CasADi's dense
 * shortcut. An empty block lists ncol + 1 zero column offsets (trailing zeros are unread). */
#define DENSE(nr, nc) {nr, nc, 1}
#define EMPTY(nr, nc) {nr, nc, 0, 0, 0, 0, 0, 0, 0, 0}

typedef struct {
    pt_eval_fn eval;
    int n_c;                          /* length of the constant input */
    const casadi_int *sp_c;           /* the constant input, dense */
    const casadi_int *sp_jac_c;       /* d y / d c: empty 4 x n_c */
    const casadi_int *sp_jj_y_c;      /* d2 y / dx dc etc.: empty (4 numel) x n_c */
    const casadi_int *sp_jj_x_c;      /* empty 16 x n_c */
    const casadi_int *sp_jj_c[4];     /* blocks of d(dy/dc): empty (4 n_c) x (4, 1, n_c, 4) */
    const char *name_c;
} pt_cfun;

static const casadi_int SP_X[] = DENSE(4, 1), SP_U[] = DENSE(1, 1), SP_Y_EMPTY[] = EMPTY(4, 1);
static const casadi_int SP_JX[] = DENSE(4, 4), SP_JU[] = DENSE(4, 1);
static const casadi_int SP_JX_EMPTY[] = EMPTY(4, 4);
static const casadi_int SP_HXX[] = DENSE(16, 4), SP_HXU[] = DENSE(16, 1);
static const casadi_int SP_HX_EMPTY[] = EMPTY(16, 4);

static const casadi_int SP_C6[] = DENSE(6, 1), SP_JC6[] = EMPTY(4, 6);
static const casadi_int SP_HXC6[] = EMPTY(16, 6), SP_HCX6[] = EMPTY(24, 4);
static const casadi_int SP_HCU6[] = EMPTY(24, 1), SP_HCC6[] = EMPTY(24, 6);
static const casadi_int SP_C7[] = DENSE(7, 1), SP_JC7[] = EMPTY(4, 7);
static const casadi_int SP_HXC7[] = EMPTY(16, 7), SP_HCX7[] = EMPTY(28, 4);
static const casadi_int SP_HCU7[] = EMPTY(28, 1), SP_HCC7[] = EMPTY(28, 7);

static const pt_cfun ODE = {ode_eval, 6, SP_C6, SP_JC6, SP_JC6, SP_HXC6,
                            {SP_HCX6, SP_HCU6, SP_HCC6, SP_HCX6}, "p"};
static const pt_cfun RK4 = {rk4_eval, 7, SP_C7, SP_JC7, SP_JC7, SP_HXC7,
                            {SP_HCX7, SP_HCU7, SP_HCC7, SP_HCX7}, "c"};

static const casadi_int N_IN[3] = {3, 4, 7}, N_OUT[3] = {1, 3, 12};

static const char *name_in(const pt_cfun *f, int level, casadi_int i)
{
    static const char *names[7] = {"x", "u", 0, "out_y", "out_jac_y_x", "out_jac_y_u",
                                   "out_jac_y_c"};
    if (i < 0 || i >= N_IN[level]) return 0;
    return i == 2 ? f->name_c : names[i];
}

static const char *name_out(int level, casadi_int i)
{
    static const char *names[3][12] = {
        {"y"},
        {"jac_y_x", "jac_y_u", "jac_y_c"},
        {"jac_jac_y_x_x", "jac_jac_y_x_u", "jac_jac_y_x_c", "jac_jac_y_x_out_y",
         "jac_jac_y_u_x", "jac_jac_y_u_u", "jac_jac_y_u_c", "jac_jac_y_u_out_y",
         "jac_jac_y_c_x", "jac_jac_y_c_u", "jac_jac_y_c_c", "jac_jac_y_c_out_y"}};
    return (i >= 0 && i < N_OUT[level]) ? names[level][i] : 0;
}

static const casadi_int *sparsity_in(const pt_cfun *f, int level, casadi_int i)
{
    if (i < 0 || i >= N_IN[level]) return 0;
    switch (i) {
    case 0: return SP_X;
    case 1: return SP_U;
    case 2: return f->sp_c;
    case 3: return SP_Y_EMPTY;
    case 4: return SP_JX_EMPTY;
    case 5: return SP_Y_EMPTY;
    default: return f->sp_jac_c;
    }
}

static const casadi_int *sparsity_out(const pt_cfun *f, int level, casadi_int i)
{
    if (i < 0 || i >= N_OUT[level]) return 0;
    if (level == 0) return SP_X;
    if (level == 1) return i == 0 ? SP_JX : i == 1 ? SP_JU : f->sp_jac_c;
    switch (i) { /* d(jac_y_x)/d{x,u,c,y}, d(jac_y_u)/d{...}, d(jac_y_c)/d{...} */
    case 0: return SP_HXX;
    case 1: return SP_HXU;
    case 2: return f->sp_jj_x_c;
    case 3: return SP_HX_EMPTY;
    case 4: return SP_JX;
    case 5: return SP_JU;
    case 6: return f->sp_jj_y_c;
    case 7: return SP_JX_EMPTY;
    default: return f->sp_jj_c[i - 8];
    }
}

/* Evaluate one level; NULL inputs are zeros, NULL outputs are not wanted. */
static int eval(const pt_cfun *f, int level, const casadi_real **arg, casadi_real **res)
{
    double x[NX] = {0}, u = 0.0, c[8] = {0}, y[NX], J[NX * NZ], H[NX * NZ * NZ];
    if (arg[0]) memcpy(x, arg[0], sizeof x);
    if (arg[1]) u = arg[1][0];
    if (arg[2]) memcpy(c, arg[2], (size_t)f->n_c * sizeof(double));
    f->eval(level, x, u, c, y, J, H);
    if (level == 0) {
        if (res[0]) memcpy(res[0], y, sizeof y);
        return 0;
    }
    if (level == 1) { /* column-major: (i, a) at i + 4 a */
        for (int i = 0; i < NX; ++i) {
            if (res[0]) for (int a = 0; a < NX; ++a) res[0][i + NX * a] = J[NZ * i + a];
            if (res[1]) res[1][i] = J[NZ * i + NX];
        }
        return 0;
    }
    /* jac_jac_y_x_x (16x4): row i + 4 j, column k; jac_jac_y_x_u (16x1); jac_jac_y_u_x (4x4);
     * jac_jac_y_u_u (4x1). H[i][a][b] = H[(NZ i + a) NZ + b]. */
#define HESS(i, a, b) H[(NZ * (i) + (a)) * NZ + (b)]
    for (int i = 0; i < NX; ++i) {
        for (int k = 0; k < NZ; ++k) {
            for (int j = 0; j < NX; ++j) {
                if (k < NX && res[0]) res[0][(i + NX * j) + 4 * NX * k] = HESS(i, j, k);
                if (k == NX && res[1]) res[1][i + NX * j] = HESS(i, j, NX);
            }
            if (k < NX && res[4]) res[4][i + NX * k] = HESS(i, NX, k);
        }
        if (res[5]) res[5][i] = HESS(i, NX, NX);
    }
#undef HESS
    return 0;
}

static int work(casadi_int level, casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw,
                casadi_int *sz_w)
{
    if (sz_arg) *sz_arg = N_IN[level];
    if (sz_res) *sz_res = N_OUT[level];
    if (sz_iw) *sz_iw = 0;
    if (sz_w) *sz_w = 0;
    return 0;
}

/* The exported symbols of one level of one function. */
#define PT_LEVEL(SYM, CF, LEVEL)                                                               \
    EXPORT int SYM(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, \
                   int mem)                                                                    \
    {                                                                                          \
        (void)iw, (void)w, (void)mem;                                                          \
        return eval(&CF, LEVEL, arg, res);                                                     \
    }                                                                                          \
    EXPORT casadi_int SYM##_n_in(void) { return N_IN[LEVEL]; }                                 \
    EXPORT casadi_int SYM##_n_out(void) { return N_OUT[LEVEL]; }                               \
    EXPORT const char *SYM##_name_in(casadi_int i) { return name_in(&CF, LEVEL, i); }          \
    EXPORT const char *SYM##_name_out(casadi_int i) { return name_out(LEVEL, i); }             \
    EXPORT const casadi_int *SYM##_sparsity_in(casadi_int i) { return sparsity_in(&CF, LEVEL, i); } \
    EXPORT const casadi_int *SYM##_sparsity_out(casadi_int i) { return sparsity_out(&CF, LEVEL, i); } \
    EXPORT int SYM##_work(casadi_int *a, casadi_int *r, casadi_int *iw, casadi_int *w)           \
    {                                                                                          \
        return work(LEVEL, a, r, iw, w);                                                       \
    }

#define PT_CASADI_FUNCTION(NAME, CF)                                                           \
    PT_LEVEL(NAME, CF, 0)                                                                      \
    PT_LEVEL(jac_##NAME, CF, 1)                                                                \
    PT_LEVEL(jac_jac_##NAME, CF, 2)                                                            \
    EXPORT int NAME##_diff_in(casadi_int i) { return i != 2; }                                 \
    EXPORT int NAME##_diff_out(casadi_int i) { return i == 0; }

PT_CASADI_FUNCTION(pt_ode, ODE)
PT_CASADI_FUNCTION(pt_rk4, RK4)
