/* The walking shoulder of samples/scenes/cape_walk.json (its pin "motion" keys: 0.5 m/s forward
 * with a bob and a sway), for the benchmarks that drive the cape's top row themselves through
 * drape_surface_set_pin_targets (bench_tethers, bench_frame_rate). */
#ifndef DRAPE_SAMPLES_CAPE_WALK_H
#define DRAPE_SAMPLES_CAPE_WALK_H

#include <string.h>

/// The shoulder's offset from its rest place at time t (s), in metres: linear between the keys.
static inline void cape_walk_offset(double t, double out[3])
{
    static const double time[7] = {0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
    static const double key[7][3] = {{0, 0, 0}, {0.03, 0.02, 0.15}, {0, 0, 0.5}, {-0.03, 0.02, 0.75},
                                     {0, 0, 1.0}, {0.03, 0.02, 1.25}, {0, 0, 1.5}};
    int i = 0;
    if (t >= time[6]) {
        memcpy(out, key[6], sizeof key[6]);
        return;
    }
    if (t < 0) t = 0;
    while (time[i + 1] <= t) ++i;
    const double f = (t - time[i]) / (time[i + 1] - time[i]);
    for (int a = 0; a < 3; ++a) out[a] = key[i][a] + f * (key[i + 1][a] - key[i][a]);
}

#endif
