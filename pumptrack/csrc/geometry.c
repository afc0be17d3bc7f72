/* Registry of track geometries: an evaluator (a generated closed-form jet, or pt_jet_fourier)
 * and a private copy of its data (track parameters or fitted coefficients). An id stays valid
 * for the life of the process; CasADi externals receive it in their constant input. */
#include <stdlib.h>
#include <string.h>

#include "geometry.h"

#define PT_MAX_GEOMETRIES 1024

typedef struct {
    pt_jet_fn fn;
    double *data;
} pt_geometry;

static pt_geometry geometries[PT_MAX_GEOMETRIES];
static int n_geometries;

int pt_geometry_add(pt_jet_fn fn, long n_data, const double *data)
{
    if (!fn || n_data < 0 || n_geometries >= PT_MAX_GEOMETRIES) return -1;
    double *copy = malloc((size_t)(n_data > 0 ? n_data : 1) * sizeof(double));
    if (!copy) return -1;
    if (n_data > 0) memcpy(copy, data, (size_t)n_data * sizeof(double));
    geometries[n_geometries].fn = fn;
    geometries[n_geometries].data = copy;
    return n_geometries++;
}

int pt_geometry_jet(int id, int order, double s, double *jet)
{
    if (id < 0 || id >= n_geometries) return -1;
    geometries[id].fn(order, s, geometries[id].data, jet);
    return 0;
}
