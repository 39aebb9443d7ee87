/* Row bands: the runner and the force passes over them (src/bands.h). */
#include "bands.h"

#include "effects.h"
#include "model.h"
#include "stability.h"

void drape_bands_run(const drape_world* world, const surface* s, int parallel, drape_task_fn* task, void* context)
{
    if (parallel && world->def.enqueue_task && s->band_count > 1) {
        void* token = world->def.enqueue_task(task, s->band_count, 1, context, world->def.task_user);
        if (token) world->def.finish_task(token, world->def.task_user);
    } else {
        task(0, s->band_count, 0, context);
    }
}

static void stress_band(const bands_pass* pass, int32_t b)
{
    surface* s = pass->s;
    if (pass->save) {
        drape_guard_save_band(s, b);
        drape_guard_sum_band(s, b, 0, pass->flags & MODEL_WIDE);
    }
    const band_range r = band_range_of(s, b);
    int32_t degenerate = 0;
    s->band_energy[b] = drape_model_stress_rows(s, r.row0, r.row1, pass->flags, &degenerate, s->band_scratch + 9 * s->m * b);
    s->band_degenerate[b] = degenerate;
}

static void stress_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    const bands_pass* pass = (const bands_pass*)context;
    /* The task callbacks are the caller's: a range outside [0, band_count) would write past the arrays. */
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= pass->s->band_count);
    for (int32_t b = begin; b < end; ++b) stress_band(pass, b);
}

double drape_bands_stress(bands_pass* pass, int parallel)
{
    surface* s = pass->s;
    drape_bands_run(pass->world, s, parallel, stress_task, pass);
    double energy = 0;
    int32_t degenerate = 0;
    for (int32_t b = 0; b < s->band_count; ++b) {
        energy += s->band_energy[b];
        degenerate += s->band_degenerate[b];
    }
    if (pass->flags & (MODEL_CURVATURE | MODEL_NORMALS)) s->degenerate_nodes = degenerate;
    pass->save = 0;
    return energy;
}

void drape_bands_gather_band(const bands_pass* pass, int32_t b)
{
    surface* s = pass->s;
    const band_range r = band_range_of(s, b);
    drape_model_gather_rows(s, r.row0, r.row1, pass->flags, s->band_scratch + 9 * s->m * b);
    if (pass->fields) drape_effects_add_field_forces(pass->world, s, pass->fields, r.row0, r.row1, pass->flags & MODEL_WIDE);
}

static void gather_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    const bands_pass* pass = (const bands_pass*)context;
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= pass->s->band_count);
    for (int32_t b = begin; b < end; ++b) drape_bands_gather_band(pass, b);
}

void drape_bands_gather(bands_pass* pass, int parallel)
{
    drape_bands_run(pass->world, pass->s, parallel, gather_task, pass);
}
