/* The one table from DRAPE_INTEGRATOR_* to its scheme (src/scheme.h). */
#include "scheme.h"

static const drape_scheme* const scheme_table[] = {
    [DRAPE_INTEGRATOR_EULER] = &drape_scheme_euler,
    [DRAPE_INTEGRATOR_VERLET] = &drape_scheme_verlet,
    [DRAPE_INTEGRATOR_SEMI_IMPLICIT] = &drape_scheme_semi_implicit,
    [DRAPE_INTEGRATOR_IMPLICIT] = &drape_scheme_implicit,
};

#define SCHEME_COUNT ((int32_t)(sizeof scheme_table / sizeof scheme_table[0]))

const drape_scheme* drape_scheme_of(int32_t integrator)
{
    /* A gap in the values would leave a NULL row, which says the same as a value out of range. */
    return integrator >= 0 && integrator < SCHEME_COUNT ? scheme_table[integrator] : NULL;
}

void drape_scheme_bytes_bound(size_t* fixed, size_t* per_node)
{
    *fixed = 0;
    *per_node = 0;
    for (int32_t i = 0; i < SCHEME_COUNT; ++i) {
        const drape_scheme* scheme = scheme_table[i];
        if (scheme == NULL) continue;
        const size_t f = scheme->bytes_fixed ? scheme->bytes_fixed() : 0, p = scheme->bytes_per_node ? scheme->bytes_per_node() : 0;
        *fixed = f > *fixed ? f : *fixed;
        *per_node = p > *per_node ? p : *per_node;
    }
}
