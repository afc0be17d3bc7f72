/* The geometry a track hands the mechanics: its jet at s (centreline c and unit rider direction
 * n with their derivatives in s, layout in generated/pumptrack_layout.h), from a registered
 * evaluator and its data. Internal to the library: the cffi API is in pumptrack_api.h. */
#ifndef PUMPTRACK_GEOMETRY_H
#define PUMPTRACK_GEOMETRY_H

#include "pumptrack_api.h"

/* Fill jet entries up to `order` at s with geometry `id`; returns 0, or -1 for an unknown id. */
int pt_geometry_jet(int id, int order, double s, double *jet);

#endif /* PUMPTRACK_GEOMETRY_H */
