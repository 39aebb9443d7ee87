/* The world: defaults, memory size and layout, creation, surface slots and handles. */
#include "world.h"

#include "effects.h"
#include "integrators.h"
#include "model.h"
#include "vectorize.h"

#include <string.h>

#define WORLD_COOKIE 0x44524150u   /* "DRAP": marks a live world */
#define DEAD_COOKIE 0x64656164u

/* ---- results, version, log ---- */

const char* drape_result_string(drape_result result)
{
    switch (result) {
    case DRAPE_OK: return "ok";
    case DRAPE_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case DRAPE_ERROR_INVALID_DEF: return "def not made by its drape_default_* function";
    case DRAPE_ERROR_INVALID_HANDLE: return "invalid handle";
    case DRAPE_ERROR_OUT_OF_MEMORY: return "out of memory";
    case DRAPE_ERROR_BUFFER_TOO_SMALL: return "buffer too small";
    case DRAPE_ERROR_MISALIGNED: return "memory block misaligned";
    case DRAPE_ERROR_UNSTABLE: return "unstable";
    }
    return "unknown result";
}

uint32_t drape_version(void) { return DRAPE_VERSION; }

uint32_t drape_real_size(void) { return (uint32_t)sizeof(drape_real); }

static void log_message(drape_log_fn* log, void* user, const char* caller, const char* message)
{
    if (!log) return;
    char line[256];
    size_t used = 0;
    for (const char* part = caller; part && *part && used < sizeof line - 3; ++part) line[used++] = *part;
    line[used++] = ':';
    line[used++] = ' ';
    for (const char* part = message; *part && used < sizeof line - 1; ++part) line[used++] = *part;
    line[used] = 0;
    log(DRAPE_LOG_ERROR, line, user);
}

drape_result drape_world_fail(const drape_world* world, drape_result result, const char* caller, const char* message)
{
    if (world) log_message(world->def.log, world->def.log_user, caller, message);
    return result;
}

int drape_world_is_live(const drape_world* world) { return world && world->cookie == WORLD_COOKIE; }

/* ---- defaults ---- */

drape_world_def drape_default_world_def(void)
{
    drape_world_def def;
    memset(&def, 0, sizeof def);
    def.surface_capacity = 16;
    def.node_capacity = 16384;
    def.constraint_capacity = 1024;
    def.gravity[1] = (drape_real)-9.8;
    def.worker_count = 1;
    def.internal_value = DEF_COOKIE;
    return def;
}

drape_material drape_default_material(void)
{
    drape_material material;
    memset(&material, 0, sizeof material);
    material.density = (drape_real)0.2;
    for (int a = 0; a < 3; ++a) {
        material.metric[a] = 2000;
        material.curvature[a] = (drape_real)0.5;
    }
    return material;
}

drape_surface_def drape_default_surface_def(void)
{
    drape_surface_def def;
    memset(&def, 0, sizeof def);
    def.resolution[0] = 20;
    def.resolution[1] = 20;
    def.size[0] = 1;
    def.size[1] = 1;
    def.axis1[0] = 1;
    def.axis2[1] = 1;
    def.material = drape_default_material();
    def.boundary = DRAPE_BOUNDARY_INWARD;
    def.integrator = DRAPE_INTEGRATOR_EULER;
    def.substeps = 1;
    def.max_substeps = 64;
    def.sleep_speed = (drape_real)0.02;
    def.solver_tolerance = (drape_real)1e-4;
    def.solver_iterations = 50;
    def.internal_value = DEF_COOKIE;
    return def;
}

drape_pin_def drape_default_pin_def(void)
{
    drape_pin_def def;
    memset(&def, 0, sizeof def);
    def.until = DRAPE_FOREVER;
    def.internal_value = DEF_COOKIE;
    return def;
}

drape_force_def drape_default_force_def(void)
{
    drape_force_def def;
    memset(&def, 0, sizeof def);
    def.until = DRAPE_FOREVER;
    def.internal_value = DEF_COOKIE;
    return def;
}

/* ---- memory layout: world header, slots, constraint records, then the pool ---- */

#define MAX_CAPACITY (1u << 24)

/* NULL if def (made by drape_default_world_def) is acceptable, else what is wrong with it. */
static const char* world_def_problem(const drape_world_def* def)
{
    if (def->surface_capacity == 0 || def->surface_capacity >= 65535u) return "surface_capacity must be between 1 and 65534";
    if (def->node_capacity < 9 || def->node_capacity > MAX_CAPACITY) return "node_capacity must be between 9 and 2^24";
    if (def->constraint_capacity > MAX_CAPACITY) return "constraint_capacity must be at most 2^24";
    if ((def->enqueue_task != NULL) != (def->finish_task != NULL)) return "enqueue_task and finish_task must be set together";
    if (def->worker_count == 0) return "worker_count must be at least 1";
    if (def->vector_instructions != DRAPE_VECTORS_AUTO && def->vector_instructions != DRAPE_VECTORS_BASELINE)
        return "vector_instructions must be DRAPE_VECTORS_AUTO or DRAPE_VECTORS_BASELINE";
    if (!real_all_finite(def->gravity, 3)) return "gravity must be finite";
    if (!real_all_finite(def->fluid_velocity, 3)) return "fluid_velocity must be finite";
    if (!real_is_finite(def->fluid_viscosity) || def->fluid_viscosity < 0) return "fluid_viscosity must be finite and >= 0";
    return NULL;
}

static int world_def_valid(const drape_world_def* def)
{
    return def && def->internal_value == DEF_COOKIE && !world_def_problem(def);
}

static size_t pool_bytes(const drape_world_def* def)
{
    /* Each surface: its block header and fixed part plus the slack of an unsplit gap. */
    const size_t per_surface = drape_memory_block_cost(drape_surface_bytes_fixed()) + 2 * MEMORY_ALIGN + MEMORY_ALIGN;
    return (size_t)def->surface_capacity * per_surface + (size_t)def->node_capacity * drape_surface_bytes_per_node();
}

static size_t header_bytes(const drape_world_def* def)
{
    return memory_align(sizeof(drape_world)) + memory_align(sizeof(surface_slot) * def->surface_capacity) +
           memory_align(sizeof(constraint_record) * def->constraint_capacity);
}

size_t drape_world_memory_size(const drape_world_def* def)
{
    if (!world_def_valid(def)) return 0;
    return header_bytes(def) + pool_bytes(def);
}

static void relocate_surface(void* context, uint32_t owner, unsigned char* payload)
{
    drape_world* world = (drape_world*)context;
    surface* s = (surface*)(void*)payload;
    world->slots[owner].surface = s;
    drape_surface_layout(s);
}

static uint16_t world_tag_of(const void* memory)
{
    /* Tells worlds apart without global state: a hash of the block's address (never 0). */
    uint64_t h = (uint64_t)(uintptr_t)memory * 0x9E3779B97F4A7C15ull;
    uint16_t tag = (uint16_t)(h >> 48);
    return tag ? tag : 1;
}

drape_result drape_world_create(const drape_world_def* def, void* memory, size_t bytes, drape_world** out_world)
{
    if (out_world) *out_world = NULL;
    if (!def || !memory || !out_world) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (def->internal_value != DEF_COOKIE) return DRAPE_ERROR_INVALID_DEF;
    const char* problem = world_def_problem(def);
    if (problem) {
        log_message(def->log, def->log_user, "drape_world_create", problem);
        return DRAPE_ERROR_INVALID_ARGUMENT;
    }
    if (((uintptr_t)memory & (DRAPE_MEMORY_ALIGNMENT - 1)) != 0) {
        log_message(def->log, def->log_user, "drape_world_create", "memory is not aligned to DRAPE_MEMORY_ALIGNMENT");
        return DRAPE_ERROR_MISALIGNED;
    }
    const size_t needed = drape_world_memory_size(def);
    if (bytes < needed) {
        log_message(def->log, def->log_user, "drape_world_create",
                    "the memory block is smaller than drape_world_memory_size()");
        return DRAPE_ERROR_OUT_OF_MEMORY;
    }
    unsigned char* cursor = (unsigned char*)memory;
    drape_world* world = (drape_world*)memory;
    memset(world, 0, sizeof *world);
    world->def = *def;
    world->tag = world_tag_of(memory);
    memcpy(world->gravity, def->gravity, sizeof world->gravity);
    world->fluid_viscosity = def->fluid_viscosity;
    memcpy(world->fluid_velocity, def->fluid_velocity, sizeof world->fluid_velocity);
    cursor += memory_align(sizeof(drape_world));
    world->slots = (surface_slot*)(void*)cursor;
    cursor += memory_align(sizeof(surface_slot) * def->surface_capacity);
    world->constraints = (constraint_record*)(void*)cursor;
    cursor += memory_align(sizeof(constraint_record) * def->constraint_capacity);
    for (uint32_t i = 0; i < def->surface_capacity; ++i) {
        world->slots[i].surface = NULL;
        world->slots[i].generation = 1;
        world->slots[i].next_free = i + 2 <= def->surface_capacity ? i + 2 : 0;
    }
    world->free_slot = 1;
    for (uint32_t i = 0; i < def->constraint_capacity; ++i) {
        memset(&world->constraints[i], 0, sizeof(constraint_record));
        world->constraints[i].next = i + 2 <= def->constraint_capacity ? i + 2 : 0;
    }
    world->free_constraint = def->constraint_capacity ? 1 : 0;
    world->model_flags = DRAPE_AVX2_KERNELS && def->vector_instructions == DRAPE_VECTORS_AUTO && drape_cpu_has_avx2()
                             ? MODEL_WIDE
                             : 0u;
    drape_memory_pool_init(&world->pool, cursor, pool_bytes(def), relocate_surface, world);
    world->bytes = needed;
    world->cookie = WORLD_COOKIE;
    *out_world = world;
    return DRAPE_OK;
}

drape_result drape_world_destroy(drape_world* world)
{
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
    world->cookie = DEAD_COOKIE;
    return DRAPE_OK;
}

/* The environment changed: every surface must look again. */
static void wake_all(drape_world* world)
{
    for (uint32_t i = 0; i < world->def.surface_capacity; ++i)
        if (world->slots[i].surface) drape_surface_wake_up(world->slots[i].surface);
}

drape_result drape_world_set_gravity(drape_world* world, const drape_real gravity[3])
{
    static const char caller[] = "drape_world_set_gravity";
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (!gravity || !real_all_finite(gravity, 3))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "gravity is NULL or not finite");
    if (memcmp(world->gravity, gravity, sizeof world->gravity) != 0) wake_all(world);
    memcpy(world->gravity, gravity, sizeof world->gravity);
    return DRAPE_OK;
}

drape_result drape_world_set_fluid(drape_world* world, drape_real viscosity, const drape_real velocity[3])
{
    static const char caller[] = "drape_world_set_fluid";
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (!velocity || !real_all_finite(velocity, 3) || !real_is_finite(viscosity) || viscosity < 0)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller,
                          "the viscosity must be finite and >= 0 and the velocity finite");
    if (world->fluid_viscosity != viscosity || memcmp(world->fluid_velocity, velocity, sizeof world->fluid_velocity) != 0)
        wake_all(world);
    world->fluid_viscosity = viscosity;
    memcpy(world->fluid_velocity, velocity, sizeof world->fluid_velocity);
    return DRAPE_OK;
}

drape_result drape_world_get_counters(const drape_world* world, drape_world_counters* counters)
{
    if (!drape_world_is_live(world) || !counters) return DRAPE_ERROR_INVALID_ARGUMENT;
    memset(counters, 0, sizeof *counters);
    counters->surface_count = world->surface_count;
    counters->node_count = world->node_count;
    counters->constraint_count = world->constraint_count;
    counters->bytes_used = world->pool.live_bytes;
    counters->bytes_capacity = world->pool.capacity;
    counters->avx2_kernels = (world->model_flags & MODEL_WIDE) != 0;
    return DRAPE_OK;
}

uint32_t drape_world_environment_effects(const drape_world* world)
{
    uint32_t e = 0;
    if (world->gravity[0] != 0 || world->gravity[1] != 0 || world->gravity[2] != 0) e |= EFFECT_GRAVITY;
    if (world->fluid_viscosity > 0) e |= EFFECT_FLUID;
    return e;
}

/* ---- surfaces and handles ---- */

surface* drape_world_resolve(const drape_world* world, drape_surface_id id, const char* caller)
{
    if (!drape_world_is_live(world)) return NULL;
    if (id.index1 == 0 || id.index1 > world->def.surface_capacity || id.world_tag != world->tag) {
        drape_world_fail(world, DRAPE_ERROR_INVALID_HANDLE, caller, "the handle is null or from another world");
        return NULL;
    }
    const surface_slot* slot = &world->slots[id.index1 - 1];
    if (!slot->surface || slot->generation != id.generation) {
        drape_world_fail(world, DRAPE_ERROR_INVALID_HANDLE, caller, "the handle names a destroyed surface");
        return NULL;
    }
    return slot->surface;
}

int32_t drape_surface_is_valid(const drape_world* world, drape_surface_id surface_id)
{
    if (!drape_world_is_live(world) || surface_id.index1 == 0 || surface_id.index1 > world->def.surface_capacity ||
        surface_id.world_tag != world->tag)
        return 0;
    const surface_slot* slot = &world->slots[surface_id.index1 - 1];
    return slot->surface != NULL && slot->generation == surface_id.generation;
}

static int unit_and_orthogonal(const drape_real* a, const drape_real* b)
{
    const double aa = (double)(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const double bb = (double)(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    const double ab = (double)(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
    return aa > 0.999 && aa < 1.001 && bb > 0.999 && bb < 1.001 && ab > -1e-3 && ab < 1e-3;
}

static const char* surface_def_problem(const drape_surface_def* def)
{
    if (def->resolution[0] < 3 || def->resolution[1] < 3) return "resolution must be at least 3 x 3";
    if (def->resolution[0] > 65536 || def->resolution[1] > 65536) return "resolution must be at most 65536 a side";
    if (!real_all_finite(def->size, 2) || def->size[0] <= 0 || def->size[1] <= 0) return "size must be finite and > 0";
    if (!real_all_finite(def->origin, 3) || !real_all_finite(def->axis1, 3) || !real_all_finite(def->axis2, 3))
        return "origin and axes must be finite";
    if (!unit_and_orthogonal(def->axis1, def->axis2)) return "axis1 and axis2 must be orthonormal";
    const drape_material* mat = &def->material;
    if (!real_is_finite(mat->density) || mat->density <= 0) return "material density must be finite and > 0";
    if (!real_is_finite(mat->damping) || mat->damping < 0) return "material damping must be finite and >= 0";
    if (!real_all_finite(mat->metric, 3) || !real_all_finite(mat->curvature, 3) || !real_all_finite(mat->coupling, 3))
        return "material tensors must be finite";
    for (int a = 0; a < 3; ++a)
        if (mat->metric[a] < 0 || mat->curvature[a] < 0) return "material metric and curvature must be >= 0";
    if (def->boundary != DRAPE_BOUNDARY_INWARD && def->boundary != DRAPE_BOUNDARY_ZEROED)
        return "boundary must be DRAPE_BOUNDARY_INWARD or DRAPE_BOUNDARY_ZEROED";
    if (def->integrator != DRAPE_INTEGRATOR_EULER && def->integrator != DRAPE_INTEGRATOR_VERLET &&
        def->integrator != DRAPE_INTEGRATOR_SEMI_IMPLICIT)
        return "integrator must be DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_VERLET or DRAPE_INTEGRATOR_SEMI_IMPLICIT";
    if (!real_is_finite(def->solver_tolerance) || !(def->solver_tolerance > 0) || !(def->solver_tolerance < 1))
        return "solver_tolerance must lie in (0, 1)";
    if (def->solver_iterations < 1 || def->solver_iterations > 100000) return "solver_iterations must be between 1 and 100000";
    if ((def->substeps < 1 && def->substeps != DRAPE_SUBSTEPS_AUTO) || def->substeps > 100000)
        return "substeps must be between 1 and 100000, or DRAPE_SUBSTEPS_AUTO";
    if (def->max_substeps < 1 || def->max_substeps > 100000) return "max_substeps must be between 1 and 100000";
    if (!real_is_finite(def->max_speed) || def->max_speed < 0) return "max_speed must be finite and >= 0";
    if (!real_is_finite(def->sleep_speed) || def->sleep_speed < 0) return "sleep_speed must be finite and >= 0";
    const double h1 = (double)def->size[0] / (def->resolution[0] - 1), h2 = (double)def->size[1] / (def->resolution[1] - 1);
    if (!(h1 > 1e-6 && h2 > 1e-6 && h1 < 1e6 && h2 < 1e6)) return "grid spacing must lie in [1e-6, 1e6]";
    return NULL;
}

drape_result drape_surface_create(drape_world* world, const drape_surface_def* def, drape_surface_id* out_surface)
{
    static const char caller[] = "drape_surface_create";
    if (out_surface) memset(out_surface, 0, sizeof *out_surface);
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (!def || !out_surface) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "def or out_surface is NULL");
    if (def->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, "the def was not made by drape_default_surface_def()");
    const char* problem = surface_def_problem(def);
    if (problem) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, problem);
    const int32_t m = def->resolution[0], n = def->resolution[1];
    const uint64_t count = (uint64_t)m * (uint64_t)n;
    if (world->free_slot == 0)
        return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, "the world's surface capacity is used up");
    if (count > world->def.node_capacity - world->node_count)
        return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, "the world's node capacity is used up");
    const uint32_t slot_index = world->free_slot - 1;
    unsigned char* block = drape_memory_pool_alloc(&world->pool, drape_surface_bytes(m, n), slot_index);
    if (!block) return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, "the memory block is full");
    surface_slot* slot = &world->slots[slot_index];
    world->free_slot = slot->next_free;
    surface* s = (surface*)(void*)block;
    memset(s, 0, sizeof *s);
    s->m = m;
    s->n = n;
    s->count = (int32_t)count;
    drape_surface_layout(s);
    drape_surface_init(s, def);
    slot->surface = s;
    slot->next_free = 0;
    world->surface_count += 1;
    world->node_count += (uint32_t)count;
    out_surface->index1 = slot_index + 1;
    out_surface->generation = slot->generation;
    out_surface->world_tag = world->tag;
    return DRAPE_OK;
}

drape_result drape_surface_destroy(drape_world* world, drape_surface_id surface_id)
{
    surface* s = drape_world_resolve(world, surface_id, "drape_surface_destroy");
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    surface_slot* slot = &world->slots[surface_id.index1 - 1];
    drape_effects_release_constraints(world, &s->pin_head, &s->pin_tail, &s->pin_count);
    drape_effects_release_constraints(world, &s->force_head, &s->force_tail, &s->force_count);
    world->node_count -= (uint32_t)s->count;
    world->surface_count -= 1;
    drape_memory_pool_free(&world->pool, (unsigned char*)s);
    slot->surface = NULL;
    const uint16_t next_generation = (uint16_t)(slot->generation + 1);
    slot->generation = next_generation ? next_generation : 1;
    slot->next_free = world->free_slot;
    world->free_slot = surface_id.index1;
    return DRAPE_OK;
}

/* Surfaces of at least this many bands share their bands out among the workers, one surface
 * after the other; smaller ones are shared out whole. Either way each surface's arithmetic is
 * the same, so the result does not depend on the threads. */
#define WORLD_PARALLEL_BANDS 4

typedef struct world_step_work {
    drape_world* world;
    drape_real dt;
} world_step_work;

static void step_small_surfaces(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    world_step_work* work = (world_step_work*)context;
    for (int32_t i = begin; i < end; ++i) {
        surface* s = work->world->slots[i].surface;
        if (s && s->band_count < WORLD_PARALLEL_BANDS) s->last_result = drape_integrator_step(work->world, s, work->dt, 0);
    }
}

drape_result drape_world_step(drape_world* world, drape_real dt)
{
    static const char caller[] = "drape_world_step";
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (!real_is_finite(dt) || dt <= 0)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "dt must be finite and > 0");
    const int32_t slots = (int32_t)world->def.surface_capacity;
    world_step_work work;
    work.world = world;
    work.dt = dt;
    if (world->def.enqueue_task) {
        void* token = world->def.enqueue_task(step_small_surfaces, slots, 1, &work, world->def.task_user);
        if (token) world->def.finish_task(token, world->def.task_user);
    } else {
        step_small_surfaces(0, slots, 0, &work);
    }
    drape_result result = DRAPE_OK;
    for (int32_t i = 0; i < slots; ++i) {
        surface* s = world->slots[i].surface;
        if (!s) continue;
        if (s->band_count >= WORLD_PARALLEL_BANDS) s->last_result = drape_integrator_step(world, s, dt, 1);
        if (s->last_result != DRAPE_OK && result == DRAPE_OK) result = s->last_result;
    }
    return result;
}
