/* The local frame: an origin that follows its surface. */
#include "local_frame.h"

#include <math.h>

double drape_local_frame_largest(const drape_real* values, int32_t count, double largest)
{
    for (int32_t i = 0; i < count; ++i) {
        const double v = fabs((double)values[i]);
        largest = v > largest || v != v ? v : largest;
        if (largest != largest) return HUGE_VAL;
    }
    return largest;
}

static void shift(drape_real* values, int32_t count, drape_real by)
{
    for (int32_t i = 0; i < count; ++i) values[i] -= by;
}

void drape_local_frame_follow(drape_world* world, surface* s)
{
    const double w = (double)s->h1 * (double)(s->m - 1), h = (double)s->h2 * (double)(s->n - 1);
    const double reach = 4 * (w > h ? w : h) + 1;
    const double probe[3] = {(double)s->x[0], (double)s->y[0], (double)s->z[0]};
    if (fabs(probe[0]) <= reach && fabs(probe[1]) <= reach && fabs(probe[2]) <= reach) return;
    const drape_real* const arrays[6] = {s->x, s->y, s->z, s->rx, s->ry, s->rz};
    double largest = 0;
    for (int a = 0; a < 6; ++a) largest = drape_local_frame_largest(arrays[a], s->count, largest);
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c))
        if (c->has_target) largest = drape_local_frame_largest(c->value, 3, largest);
    if (!(largest < DRAPE_MAX_COORDINATE * 4)) return; /* not finite: the guard deals with it */
    /* The shift is a multiple of quantum, the spacing of floats at the largest magnitude: a whole
     * number of every value's ulps, and itself exact in drape_real. */
    double top = 1;
    while (top < largest) top *= 2;
    const double quantum = top * (double)REAL_EPSILON;
    drape_real by[3];
    for (int a = 0; a < 3; ++a) by[a] = (drape_real)(floor(probe[a] / quantum + 0.5) * quantum);
    shift(s->x, s->count, by[0]);
    shift(s->y, s->count, by[1]);
    shift(s->z, s->count, by[2]);
    shift(s->rx, s->count, by[0]);
    shift(s->ry, s->count, by[1]);
    shift(s->rz, s->count, by[2]);
    static const drape_real identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const drape_real back[3] = {-by[0], -by[1], -by[2]};
    drape_constraints_move_targets(&world->constraints, &s->pins, identity, back);
    for (int a = 0; a < 3; ++a) s->origin[a] += (double)by[a];
}
