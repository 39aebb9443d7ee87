/* Time integration: the paper's explicit Euler (eqs. 17-19) and Verlet (eq. 20). */
#ifndef DRAPE_INTEGRATORS_H
#define DRAPE_INTEGRATORS_H

#include "world.h"

/// Advances one surface by dt in its substeps and counts one iteration; with parallel set, its
/// row bands go through the world's task callbacks.
drape_result drape_integrator_step(drape_world* world, surface* s, drape_real dt, int parallel);

/// Runs task over the surface's row bands, through the world's task callbacks when parallel is
/// set and the world has them, else on the calling thread (the sums stay in band order).
void drape_integrator_run_bands(const drape_world* world, const surface* s, int parallel, drape_task_fn* task, void* context);

#endif
