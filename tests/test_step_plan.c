/* The step's plan (src/step.h): the stages each substep runs, in order, for each integrator and
 * effect set. The golden digests (tests/golden.h) pin the bytes a plan gives; this pins the order
 * itself, through drape_step_plan_of. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "../src/step.h"

static const char* const stage_names[STAGE_COUNT] = {
    "STRESS", "BEGIN", "GATHER", "POINT_FORCES", "CUSTOM_FORCES", "PINS_AHEAD", "ADVANCE", "CLAMP",
    "CONTACT", "CONTACT_EDGES", "CUSTOM_CONSTRAIN", "PINS", "BAND_FUSED", "TETHERS", "BAND_TETHERS", "SELF_COLLISION", "GUARD_SUMS",
};

/* Most stages an expected row lists; the row ends at the first STAGE_COUNT. */
#define ROW_STAGES 13

typedef struct plan_row {
    int32_t integrator;
    uint32_t effects;
    int clamp;
    int32_t sums;                 ///< the expected step_plan.sums
    int32_t stages[ROW_STAGES];   ///< the expected stages, then STAGE_COUNT
} plan_row;

#define END STAGE_COUNT
#define EVERYTHING (EFFECT_CURVATURE | EFFECT_GRAVITY | EFFECT_DAMPING | EFFECT_FLUID | EFFECT_PINS | EFFECT_FORCES | \
                    EFFECT_CUSTOM | EFFECT_CONTACT | EFFECT_TETHERS | EFFECT_SELF_COLLISION)

static const plan_row rows[] = {
    /* Explicit, no custom effect: two passes over the bands, the second fused; the guard's sums in the last. */
    {DRAPE_INTEGRATOR_EULER, 0, 0, 1, {STAGE_STRESS, STAGE_BAND_FUSED, END}},
    {DRAPE_INTEGRATOR_EULER, EFFECT_GRAVITY | EFFECT_PINS | EFFECT_FORCES | EFFECT_CONTACT, 1, 1,
     {STAGE_STRESS, STAGE_BAND_FUSED, END}},
    {DRAPE_INTEGRATOR_EULER, EFFECT_PINS | EFFECT_TETHERS | EFFECT_SELF_COLLISION, 0, 2,
     {STAGE_STRESS, STAGE_BAND_FUSED, STAGE_BAND_TETHERS, STAGE_SELF_COLLISION, END}},
    {DRAPE_INTEGRATOR_VERLET, EFFECT_GRAVITY | EFFECT_FLUID | EFFECT_PINS | EFFECT_TETHERS, 1, 2,
     {STAGE_STRESS, STAGE_BAND_FUSED, STAGE_BAND_TETHERS, END}},
    /* Explicit with a custom effect: the stages one by one, the custom phases around the update. */
    {DRAPE_INTEGRATOR_EULER, EFFECT_CUSTOM, 0, -1,
     {STAGE_STRESS, STAGE_GATHER, STAGE_CUSTOM_FORCES, STAGE_ADVANCE, STAGE_CUSTOM_CONSTRAIN, STAGE_GUARD_SUMS, END}},
    {DRAPE_INTEGRATOR_VERLET, EVERYTHING, 1, -1,
     {STAGE_STRESS, STAGE_GATHER, STAGE_POINT_FORCES, STAGE_CUSTOM_FORCES, STAGE_ADVANCE, STAGE_CLAMP, STAGE_CONTACT,
      STAGE_CUSTOM_CONSTRAIN, STAGE_PINS, STAGE_TETHERS, STAGE_SELF_COLLISION, STAGE_GUARD_SUMS, END}},
    /* Explicit with a collider thin enough to pass between nodes: the edges' contact after the
     * nodes', over the whole surface, so the stages one by one. */
    {DRAPE_INTEGRATOR_EULER, EFFECT_GRAVITY | EFFECT_CONTACT | EFFECT_CONTACT_EDGES, 0, -1,
     {STAGE_STRESS, STAGE_GATHER, STAGE_ADVANCE, STAGE_CONTACT, STAGE_CONTACT_EDGES, STAGE_GUARD_SUMS, END}},
    /* Semi-implicit: the forces at t, then one solve over the whole surface. */
    {DRAPE_INTEGRATOR_SEMI_IMPLICIT, 0, 0, -1, {STAGE_STRESS, STAGE_GATHER, STAGE_ADVANCE, STAGE_GUARD_SUMS, END}},
    {DRAPE_INTEGRATOR_SEMI_IMPLICIT, EFFECT_GRAVITY | EFFECT_FORCES | EFFECT_PINS | EFFECT_CONTACT | EFFECT_TETHERS, 1, -1,
     {STAGE_STRESS, STAGE_GATHER, STAGE_POINT_FORCES, STAGE_ADVANCE, STAGE_CLAMP, STAGE_CONTACT, STAGE_PINS,
      STAGE_TETHERS, STAGE_GUARD_SUMS, END}},
    /* Implicit: its begin takes the external forces (no gather, no point forces), the pins go ahead. */
    {DRAPE_INTEGRATOR_IMPLICIT, EFFECT_CONTACT | EFFECT_CONTACT_EDGES, 0, -1,
     {STAGE_STRESS, STAGE_BEGIN, STAGE_ADVANCE, STAGE_CONTACT, STAGE_CONTACT_EDGES, STAGE_GUARD_SUMS, END}},
    {DRAPE_INTEGRATOR_IMPLICIT, 0, 0, -1, {STAGE_STRESS, STAGE_BEGIN, STAGE_ADVANCE, STAGE_GUARD_SUMS, END}},
    {DRAPE_INTEGRATOR_IMPLICIT, EFFECT_GRAVITY | EFFECT_FORCES | EFFECT_PINS | EFFECT_TETHERS, 0, -1,
     {STAGE_STRESS, STAGE_BEGIN, STAGE_PINS_AHEAD, STAGE_ADVANCE, STAGE_PINS, STAGE_TETHERS, STAGE_GUARD_SUMS, END}},
    {DRAPE_INTEGRATOR_IMPLICIT, EVERYTHING, 1, -1,
     {STAGE_STRESS, STAGE_BEGIN, STAGE_CUSTOM_FORCES, STAGE_PINS_AHEAD, STAGE_ADVANCE, STAGE_CLAMP, STAGE_CONTACT,
      STAGE_CUSTOM_CONSTRAIN, STAGE_PINS, STAGE_TETHERS, STAGE_SELF_COLLISION, STAGE_GUARD_SUMS, END}},
};

static void describe(const step_plan* plan, char* out, size_t size)
{
    size_t used = 0;
    out[0] = '\0';
    for (int32_t k = 0; k < plan->count && used < size; ++k) {
        const int n = snprintf(out + used, size - used, "%s%s", k ? " " : "", stage_names[plan->stage[k]]);
        used += n > 0 ? (size_t)n : 0;
    }
}

static void each_row_gives_its_stages(void** state)
{
    (void)state;
    for (size_t r = 0; r < sizeof rows / sizeof rows[0]; ++r) {
        step_plan plan;
        drape_step_plan_of(rows[r].integrator, rows[r].effects, rows[r].clamp, &plan);
        char got[512];
        describe(&plan, got, sizeof got);
        int32_t expected = 0;
        while (rows[r].stages[expected] != END) expected += 1;
        int same = plan.count == expected && plan.sums == rows[r].sums;
        for (int32_t k = 0; same && k < expected; ++k) same = plan.stage[k] == rows[r].stages[k];
        if (!same) {
            fail_msg("row %d (integrator %d, effects 0x%x, clamp %d): got %s (sums %d)", (int)r, (int)rows[r].integrator,
                     (unsigned)rows[r].effects, rows[r].clamp, got, (int)plan.sums);
        }
    }
}

/* Over every effect set: the stages stand in their order, once each, and every effect that runs
 * in a substep has its stage (or runs inside the fused band stage). */
static void every_plan_keeps_the_order(void** state)
{
    (void)state;
    for (int32_t integrator = DRAPE_INTEGRATOR_EULER; integrator <= DRAPE_INTEGRATOR_IMPLICIT; ++integrator) {
        for (uint32_t effects = 0; effects <= EVERYTHING; ++effects) {
            for (int clamp = 0; clamp < 2; ++clamp) {
                step_plan plan;
                drape_step_plan_of(integrator, effects, clamp, &plan);
                int has[STAGE_COUNT];
                memset(has, 0, sizeof has);
                assert_true(plan.count >= 2 && plan.count <= STEP_PLAN_CAPACITY);
                assert_int_equal(plan.stage[0], STAGE_STRESS);
                for (int32_t k = 0; k < plan.count; ++k) {
                    assert_true(plan.stage[k] < STAGE_COUNT);
                    if (k > 0) assert_true(plan.stage[k] > plan.stage[k - 1]);
                    has[plan.stage[k]] = 1;
                }
                const int fused = has[STAGE_BAND_FUSED];
                assert_int_equal(fused, integrator <= DRAPE_INTEGRATOR_VERLET && !(effects & EFFECT_CUSTOM));
                /* The guard's sums: in the last band stage of a fused plan, else a stage of their own, last. */
                if (fused) {
                    assert_int_equal(plan.sums, has[STAGE_BAND_TETHERS] ? 2 : 1);
                    assert_false(has[STAGE_GUARD_SUMS]);
                } else {
                    assert_int_equal(plan.sums, -1);
                    assert_int_equal(plan.stage[plan.count - 1], STAGE_GUARD_SUMS);
                    assert_true(has[STAGE_ADVANCE]);
                    assert_int_equal(has[STAGE_CLAMP], clamp);
                    assert_int_equal(has[STAGE_CONTACT], (effects & EFFECT_CONTACT) != 0);
                    assert_int_equal(has[STAGE_PINS], (effects & EFFECT_PINS) != 0);
                    assert_int_equal(has[STAGE_CUSTOM_FORCES], (effects & EFFECT_CUSTOM) != 0);
                    assert_int_equal(has[STAGE_CUSTOM_CONSTRAIN], (effects & EFFECT_CUSTOM) != 0);
                    assert_int_equal(has[STAGE_BEGIN], integrator == DRAPE_INTEGRATOR_IMPLICIT);
                    assert_int_equal(has[STAGE_GATHER], integrator != DRAPE_INTEGRATOR_IMPLICIT);
                    assert_int_equal(has[STAGE_POINT_FORCES],
                                     integrator != DRAPE_INTEGRATOR_IMPLICIT && (effects & EFFECT_FORCES) != 0);
                    assert_int_equal(has[STAGE_PINS_AHEAD],
                                     integrator == DRAPE_INTEGRATOR_IMPLICIT && (effects & EFFECT_PINS) != 0);
                }
                assert_int_equal(has[STAGE_TETHERS] + has[STAGE_BAND_TETHERS], (effects & EFFECT_TETHERS) != 0);
                assert_int_equal(has[STAGE_SELF_COLLISION], (effects & EFFECT_SELF_COLLISION) != 0);
            }
        }
    }
}

/* The table covers exactly the DRAPE_INTEGRATOR_* values, and the traits say what each scheme is. */
static void the_table_has_one_row_per_integrator(void** state)
{
    (void)state;
    assert_null(drape_scheme_of(-1));
    assert_null(drape_scheme_of(DRAPE_INTEGRATOR_IMPLICIT + 1));
    const drape_scheme* euler = drape_scheme_of(DRAPE_INTEGRATOR_EULER);
    const drape_scheme* verlet = drape_scheme_of(DRAPE_INTEGRATOR_VERLET);
    const drape_scheme* semi = drape_scheme_of(DRAPE_INTEGRATOR_SEMI_IMPLICIT);
    const drape_scheme* implicit = drape_scheme_of(DRAPE_INTEGRATOR_IMPLICIT);
    assert_ptr_equal(euler, &drape_scheme_euler);
    assert_ptr_equal(verlet, &drape_scheme_verlet);
    assert_ptr_equal(semi, &drape_scheme_semi_implicit);
    assert_ptr_equal(implicit, &drape_scheme_implicit);
    /* A band-local scheme advances band by band; the others over the whole surface. */
    for (int32_t i = DRAPE_INTEGRATOR_EULER; i <= DRAPE_INTEGRATOR_IMPLICIT; ++i) {
        const drape_scheme* scheme = drape_scheme_of(i);
        assert_int_equal(scheme->advance_band != NULL, (scheme->traits & SCHEME_BAND_LOCAL) != 0);
        assert_int_equal(scheme->advance != NULL, !(scheme->traits & SCHEME_BAND_LOCAL));
        assert_int_equal(scheme->begin != NULL, !(scheme->traits & SCHEME_FORCES_AT_T));
        assert_int_equal(scheme->layout != NULL, scheme->bytes != NULL);
    }
    assert_true(verlet->traits & SCHEME_HALF_STEP_VELOCITY);
    assert_false(euler->traits & SCHEME_HALF_STEP_VELOCITY);
    assert_true((euler->traits & SCHEME_EXPLICIT_LIMIT) && (verlet->traits & SCHEME_EXPLICIT_LIMIT));
    assert_false((semi->traits | implicit->traits) & SCHEME_EXPLICIT_LIMIT);
    assert_true(implicit->traits & SCHEME_PINS_AHEAD);
    assert_true(implicit->traits & SCHEME_SOLVE_OWNS_VELOCITY);
    assert_true(implicit->longest_substep > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(each_row_gives_its_stages),
        cmocka_unit_test(every_plan_keeps_the_order),
        cmocka_unit_test(the_table_has_one_row_per_integrator),
    };
    return cmocka_run_group_tests_name("step_plan", tests, NULL, NULL);
}
