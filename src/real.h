/* Scalar helpers of the core: the drape_real type's math functions and finiteness tests. */
#ifndef DRAPE_REAL_H
#define DRAPE_REAL_H

#include "drape/drape.h"
#include <float.h>
#include <math.h>

#ifdef DRAPE_DOUBLE
#define real_sqrt sqrt
#define real_fabs fabs
#define REAL_EPSILON DBL_EPSILON
#define REAL_MIN DBL_MIN
#define REAL_MAX DBL_MAX
#else
#define real_sqrt sqrtf
#define real_fabs fabsf
#define REAL_EPSILON FLT_EPSILON
#define REAL_MIN FLT_MIN
#define REAL_MAX FLT_MAX
#endif

/// 1 if x is neither NaN nor infinite.
static inline int real_is_finite(drape_real x) { return x - x == x - x; }

/// 1 if all count values are finite.
static inline int real_all_finite(const drape_real* values, size_t count)
{
    drape_real sum = 0;
    for (size_t i = 0; i < count; ++i) sum += values[i] - values[i];
    return sum == 0;
}

/// 1 if all count values lie within [-limit, limit] (NaN fails).
static inline int real_all_within(const drape_real* values, size_t count, double limit)
{
    for (size_t i = 0; i < count; ++i)
        if (!((double)values[i] <= limit && (double)values[i] >= -limit)) return 0;
    return 1;
}

#endif
