/* Writers of the derivative blocks shared by csrc/casadi_external.c (one interval) and
 * csrc/casadi_horizon.c (N intervals). Internal to the library: not part of the cffi API.
 *
 * An external's differentiated inputs (before its constant input c) split z into consecutive
 * parts: (x, u) for a step of fixed h, (x, u, dt) for a free step (pt_signature). J = dy/dz
 * (ny x nd row-major) and H = d2y/dz2 (ny x nd x nd) are those of one interval k, for an output
 * y of ny entries (the dynamics: 4; the path quantities: 4 PT_N_PATH). Blocks are written as
 * the nonzeros of interval k of a block-diagonal matrix in CasADi's column-major order; for a
 * single interval (k = 0) that is the dense column-major block. NULL outputs are skipped.
 * res[] indices follow CasADi's jac_F / jac_jac_F / adj1_F / jac_adj1_F output lists: one
 * block per (output, input) pair, output-major. */
#ifndef PUMPTRACK_CASADI_BLOCKS_H
#define PUMPTRACK_CASADI_BLOCKS_H

#include "pumptrack_layout.h"

/* Entries of z of a free step: (x, u, h). */
#define PT_NZ_DT (PT_NZ + 1)
#define PT_MAX_PARTS 3

typedef struct {
    int n;                   /* differentiated inputs: 2 (x, u) or 3 (x, u, dt) */
    int size[PT_MAX_PARTS];  /* entries of z in each, per interval */
    int first[PT_MAX_PARTS]; /* index of its first entry in z */
    int nd;                  /* entries of z: the row length of J */
} pt_signature;

extern const pt_signature PT_SIG_STEP;    /* (x, u, c) */
extern const pt_signature PT_SIG_STEP_DT; /* (x, u, dt, c) */

/* jac_F: res[g] = dy/d(part g) (ny x size_g); the block for c (res[n]) is empty. */
void pt_write_jac(const pt_signature *s, int ny, long k, const double *J, double **res);
/* jac_jac_F of one interval: res[o (n + 2) + i] = d(dy/d part o)/d(part i). */
void pt_write_jac_jac(const pt_signature *s, int ny, const double *H, double **res);
/* adj1_F: res[g] = J_g^T lam (size_g). */
void pt_write_adj1(const pt_signature *s, int ny, long k, const double *J, const double *lam,
                   double **res);
/* jac_adj1_F: res[a (n + 3) + b] = blocks of sum_i lam_i H_i (parts a, b) and, for b = n + 2
 * (the adjoint seed), J_a^T. */
void pt_write_jac_adj1(const pt_signature *s, int ny, long k, const double *J, const double *H,
                       const double *lam, double **res);

#endif /* PUMPTRACK_CASADI_BLOCKS_H */
