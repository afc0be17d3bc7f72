/* From a closed-form track's raw jet (generated) to the jet the mechanics read: the centreline
 * part is copied, the rider and the surface-normal parts become unit vectors, by composing the
 * generated generic jet operations (layouts: generated/pumptrack_layout.h; Python twin:
 * pumptrack/tracks/compose.py). */
#include <string.h>

#include "pumptrack_api.h"
#include "pumptrack_layout.h"
#include "pumptrack_model.h"

#define N_VJET (3 * (PT_JET_ORDER + 1))

void pt_direction_unit(const double *raw, const double *part, double *out)
{
    (void)raw;
    memcpy(out, part, N_VJET * sizeof(double));
}

void pt_direction_normalise(const double *raw, const double *part, double *out)
{
    (void)raw;
    pt_normalise_jet(part, out);
}

/* cos(b) n0 + sin(b) n0 x t with t = c'/|c'|, n0 = normalise(e_z - t_z t), b = part[0..]. */
void pt_direction_banked(const double *raw, const double *part, double *out)
{
    double t[N_VJET], up[N_VJET], n0[N_VJET];
    pt_normalise_jet(raw + 3, t); /* the jet of c' is c^(1..JET_ORDER+1) */
    pt_upright_jet(t, up);
    pt_normalise_jet(up, n0);
    pt_banked_jet(t, n0, part, out);
}

void pt_compose(const double *raw, pt_direction_fn rider, pt_direction_fn normal, double *jet)
{
    double unit[N_VJET];
    memcpy(jet, raw, PT_N_JET_C * sizeof(double));
    rider(raw, raw + PT_RAW_AUX, unit);
    memcpy(jet + PT_N_JET_C, unit, N_VJET * sizeof(double));
    if (!normal) return;
    normal(raw, raw + PT_RAW_NU, unit);
    memcpy(jet + PT_JET_NU, unit, 3 * (PT_NU_ORDER + 1) * sizeof(double));
}
