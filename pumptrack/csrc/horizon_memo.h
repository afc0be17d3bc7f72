/* The last point a horizon external was evaluated at, with its RK4 steps' values and
 * derivatives, kept per thread (csrc/horizon_memo.c). Internal to the library.
 *
 * A solver's iteration evaluates several CasADi functions at one iterate: the constraints,
 * their Jacobian, the Lagrangian's gradient and Hessian. Each calls a level of the horizon
 * external (pt_rk4_horizon[_dt], jac_, adj1_, jac_adj1_) at the same point, and CasADi tells an
 * external nothing like IPOPT's new_x. The memo lets the later levels read the steps the
 * first one computed instead of computing them again. */
#ifndef PUMPTRACK_HORIZON_MEMO_H
#define PUMPTRACK_HORIZON_MEMO_H

#include "casadi_blocks.h"

/* A horizon's point: its differentiated inputs (NULL: zeros), each size[g] entries per
 * interval, and its constant input c of nc entries. */
typedef struct {
    int n_parts;
    const double *part[PT_MAX_PARTS];
    int size[PT_MAX_PARTS];
    const double *c;
    int nc;
} pt_point;

/* Steps of one horizon at its point, each part set once filled: y the values of order-0 steps
 * (NX per interval), J1 the first derivatives of order-1 steps, J2 and H the first and second
 * derivatives of order-2 steps (NX x PT_NZ_DT and NX x PT_NZ_DT x PT_NZ_DT per interval, the
 * strides of the free step; a fixed step fills the first PT_NZ columns). A level reads the
 * order it always computed (the kernels of each order round differently), so what it returns
 * does not depend on which levels ran before it. */
typedef struct {
    double *y, *J1, *J2, *H;
    int has[3]; /* per order */
} pt_steps;

/* This thread's memo for kind's point over n intervals: the one held if it is this point,
 * else emptied and keyed to it; NULL when there is no memory for it (the caller then computes
 * without). */
pt_steps *pt_memo_at(int kind, long n, const pt_point *point);

#endif /* PUMPTRACK_HORIZON_MEMO_H */
