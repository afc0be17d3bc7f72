/* The dynamics kernels a parameter vector calls for: the lossy ones (rolling resistance, air
 * drag) only when it has losses, so that the lossless model pays nothing for them. The rule is
 * pumptrack.layout.lossy's. */
#ifndef PUMPTRACK_DYNAMICS_H
#define PUMPTRACK_DYNAMICS_H

#include "pumptrack_layout.h"
#include "pumptrack_model.h"

typedef void (*pt_kernel_fn)(const double *z, const double *jet, const double *p, double *out);

typedef struct {
    pt_kernel_fn rhs, rhs_jac, sdd_hess;
    int order_rhs, order_rhs_jac, order_sdd_hess; /* jet order (and flags) each needs */
} pt_dynamics;

static inline const pt_dynamics *pt_dynamics_for(const double *p)
{
    static const pt_dynamics lossless = {pt_rhs, pt_rhs_jac, pt_sdd_hess, PT_JET_ORDER_rhs,
                                         PT_JET_ORDER_rhs_jac, PT_JET_ORDER_sdd_hess};
    static const pt_dynamics lossy = {pt_rhs_lossy, pt_rhs_jac_lossy, pt_sdd_hess_lossy,
                                      PT_JET_ORDER_rhs_lossy, PT_JET_ORDER_rhs_jac_lossy,
                                      PT_JET_ORDER_sdd_hess_lossy};
    const int has_losses = p[PT_P_C_RR] != 0.0 || p[PT_P_CDA] * p[PT_P_RHO] != 0.0;
    return has_losses ? &lossy : &lossless;
}

#endif /* PUMPTRACK_DYNAMICS_H */
