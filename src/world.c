/* The world (every drape_world_* call): defaults, memory size and layout, creation, the
 * environment, the step, and the surface slots behind the handles. */
#include "world.h"

#include "model.h"
#include "step.h"
#include "vectorize.h"

#include <string.h>

#define WORLD_COOKIE 0x44524150u   /* "DRAP": marks a live world */
#define DEAD_COOKIE 0x64656164u

uint32_t drape_version(void) { return DRAPE_VERSION; }

uint32_t drape_real_size(void) { return (uint32_t)sizeof(drape_real); }

/* The record is written on the calling thread only: while the world steps, the failures inside
 * (perhaps on worker threads) are the step's to record when it returns. */
static void record_message(const drape_world* world, const char* caller, drape_message message)
{
    if (!drape_world_is_live(world) || world->busy) return;
    world->last->message = (int32_t)message;
    drape_message_line(world->last->line, sizeof world->last->line, caller, message);
}

drape_result drape_world_fail(const drape_world* world, drape_result result, const char* caller, drape_message message)
{
    if (world) drape_log_error(world->def.log, world->def.log_user, caller, message);
    record_message(world, caller, message);
    return result;
}

const char* drape_world_last_message(const drape_world* world, int32_t* message)
{
    if (!drape_world_is_live(world)) {
        if (message) *message = DRAPE_MESSAGE_WORLD_NOT_LIVE;
        return drape_message_string(DRAPE_MESSAGE_WORLD_NOT_LIVE);
    }
    if (message) *message = world->last->message;
    return world->last->message == DRAPE_MESSAGE_NONE ? drape_message_string(DRAPE_MESSAGE_NONE) : world->last->line;
}

int drape_world_is_live(const drape_world* world)
{
    return world && world->cookie == WORLD_COOKIE && world->self == world;
}

drape_result drape_world_check_idle(const drape_world* world, const char* caller)
{
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (world->busy) return drape_world_fail(world, DRAPE_ERROR_BUSY, caller, DRAPE_MESSAGE_WORLD_BUSY);
    return DRAPE_OK;
}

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
    def.collider_capacity = 16;
    return def;
}

/* ---- memory layout: world header, slots, constraint records, then the pool ---- */

#define MAX_CAPACITY (1u << 24)

/* DRAPE_MESSAGE_NONE if def (made by drape_default_world_def) is acceptable, else what is wrong with it. */
static drape_message world_def_problem(const drape_world_def* def)
{
    if (def->surface_capacity == 0 || def->surface_capacity >= 65535u) return DRAPE_MESSAGE_WORLD_SURFACE_CAPACITY;
    if (def->node_capacity < 9 || def->node_capacity > MAX_CAPACITY) return DRAPE_MESSAGE_WORLD_NODE_CAPACITY;
    if (def->constraint_capacity > MAX_CAPACITY) return DRAPE_MESSAGE_WORLD_CONSTRAINT_CAPACITY;
    if ((def->enqueue_task != NULL) != (def->finish_task != NULL)) return DRAPE_MESSAGE_WORLD_TASK_CALLBACKS;
    if (def->worker_count == 0) return DRAPE_MESSAGE_WORLD_WORKER_COUNT;
    if (def->vector_instructions != DRAPE_VECTORS_AUTO && def->vector_instructions != DRAPE_VECTORS_BASELINE)
        return DRAPE_MESSAGE_WORLD_VECTOR_INSTRUCTIONS;
    if (!real_all_finite(def->gravity, 3)) return DRAPE_MESSAGE_GRAVITY_NOT_FINITE;
    if (!real_all_within(def->gravity, 3, DRAPE_MAX_ACCELERATION)) return DRAPE_MESSAGE_ACCELERATION_RANGE;
    if (!real_all_finite(def->fluid_velocity, 3)) return DRAPE_MESSAGE_FLUID_VELOCITY_NOT_FINITE;
    if (!real_all_within(def->fluid_velocity, 3, DRAPE_MAX_VELOCITY)) return DRAPE_MESSAGE_VELOCITY_RANGE;
    if (!real_is_finite(def->fluid_viscosity) || def->fluid_viscosity < 0) return DRAPE_MESSAGE_FLUID_VISCOSITY;
    if (def->collider_capacity > COLLIDER_MAX_CAPACITY) return DRAPE_MESSAGE_WORLD_COLLIDER_CAPACITY;
    return DRAPE_MESSAGE_NONE;
}

static int world_def_valid(const drape_world_def* def)
{
    return def && def->internal_value == DEF_COOKIE && world_def_problem(def) == DRAPE_MESSAGE_NONE;
}

static size_t pool_bytes(const drape_world_def* def)
{
    /* Each surface: its block header and fixed part plus the slack of an unsplit gap. */
    const size_t per_surface = drape_memory_block_cost(drape_layout_bytes_fixed()) + 2 * MEMORY_ALIGN + MEMORY_ALIGN;
    return (size_t)def->surface_capacity * per_surface + (size_t)def->node_capacity * drape_layout_bytes_per_node();
}

static size_t header_bytes(const drape_world_def* def)
{
    return memory_align(sizeof(drape_world)) + memory_align(sizeof(surface_slot) * def->surface_capacity) +
           memory_align(sizeof(constraint_record) * def->constraint_capacity) +
           memory_align(sizeof(collider) * def->collider_capacity);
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
    drape_layout_arrays(s);
}

static uint32_t world_tag_of(const void* memory, uint32_t epoch)
{
    /* Tells worlds apart without global state: bits 4 to 35 of the block's address (blocks are
     * 16-byte aligned), so two blocks alive at once differ unless they lie a multiple of 64 GiB
     * apart, mixed with the higher bits and with the block's epoch; never 0. */
    const uint64_t address = (uint64_t)(uintptr_t)memory;
    const uint32_t tag = ((uint32_t)(address >> 4) ^ (uint32_t)(address >> 36)) ^ (epoch * 0x9E3779B9u);
    return tag ? tag : 1;
}

/* Where a world in this block starts its generations: after the last one of a world that died
 * in the same block (its header is still there unless the block was overwritten), so that the
 * dead world's handles stay dead. When the generations run out, they start again at 1 in a new
 * epoch, which changes the block's tag: the old handles then name another world. */
typedef struct incarnation {
    uint32_t first_generation, epoch;
} incarnation;

static incarnation incarnation_in(const void* memory)
{
    const drape_world* previous = (const drape_world*)memory;
    incarnation fresh = {1, 0};
    if (previous->cookie != DEAD_COOKIE || previous->self != previous) return fresh;
    const uint32_t next = previous->last_generation + 1;
    incarnation result = {next, previous->epoch};
    if (next == 0 || next >= SLOT_LAST_GENERATION) {
        result.first_generation = 1;
        result.epoch = previous->epoch + 1;
    }
    return result;
}

int32_t drape_world_def_problem(const drape_world_def* def)
{
    if (!def) return DRAPE_MESSAGE_NULL_ARGUMENT;
    if (def->internal_value != DEF_COOKIE) return DRAPE_MESSAGE_DEF_NOT_DEFAULTED;
    return (int32_t)world_def_problem(def);
}

drape_result drape_world_create(const drape_world_def* def, void* memory, size_t bytes, drape_world** out_world)
{
    static const char caller[] = "drape_world_create";
    if (out_world) *out_world = NULL;
    if (!def || !memory || !out_world) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (def->internal_value != DEF_COOKIE) return DRAPE_ERROR_INVALID_DEF;
    const drape_message problem = world_def_problem(def);
    if (problem != DRAPE_MESSAGE_NONE) {
        drape_log_error(def->log, def->log_user, caller, problem);
        return DRAPE_ERROR_INVALID_ARGUMENT;
    }
    if (((uintptr_t)memory & (DRAPE_MEMORY_ALIGNMENT - 1)) != 0) {
        drape_log_error(def->log, def->log_user, caller, DRAPE_MESSAGE_MEMORY_MISALIGNED);
        return DRAPE_ERROR_MISALIGNED;
    }
    const size_t needed = drape_world_memory_size(def);
    if (bytes < needed) {
        drape_log_error(def->log, def->log_user, caller, DRAPE_MESSAGE_MEMORY_TOO_SMALL);
        return DRAPE_ERROR_OUT_OF_MEMORY;
    }
    unsigned char* cursor = (unsigned char*)memory;
    drape_world* world = (drape_world*)memory;
    const incarnation life = incarnation_in(memory);
    const uint32_t first_generation = life.first_generation;
    memset(world, 0, sizeof *world);
    world->def = *def;
    world->epoch = life.epoch;
    world->tag = world_tag_of(memory, life.epoch);
    world->self = world;
    world->last_generation = first_generation;
    memcpy(world->gravity, def->gravity, sizeof world->gravity);
    world->fluid_viscosity = def->fluid_viscosity;
    memcpy(world->fluid_velocity, def->fluid_velocity, sizeof world->fluid_velocity);
    cursor += memory_align(sizeof(drape_world));
    world->slots = (surface_slot*)(void*)cursor;
    cursor += memory_align(sizeof(surface_slot) * def->surface_capacity);
    drape_constraints_init(&world->constraints, (constraint_record*)(void*)cursor, def->constraint_capacity);
    cursor += memory_align(sizeof(constraint_record) * def->constraint_capacity);
    drape_colliders_init(&world->colliders, (collider*)(void*)cursor, def->collider_capacity, first_generation);
    cursor += memory_align(sizeof(collider) * def->collider_capacity);
    for (uint32_t i = 0; i < def->surface_capacity; ++i) {
        world->slots[i].surface = NULL;
        world->slots[i].generation = first_generation;
        world->slots[i].next_free = i + 2 <= def->surface_capacity ? i + 2 : 0;
    }
    world->free_slot = 1;
    world->model_flags = DRAPE_AVX2_KERNELS && def->vector_instructions == DRAPE_VECTORS_AUTO && drape_cpu_has_avx2()
                             ? MODEL_WIDE
                             : 0u;
    drape_memory_pool_init(&world->pool, cursor, pool_bytes(def), relocate_surface, world);
    world->bytes = needed;
    world->last = &world->last_storage;
    world->last->message = DRAPE_MESSAGE_NONE;
    world->cookie = WORLD_COOKIE;
    *out_world = world;
    return DRAPE_OK;
}

drape_result drape_world_destroy(drape_world* world)
{
    const drape_result idle = drape_world_check_idle(world, "drape_world_destroy");
    if (idle != DRAPE_OK) return idle;
    world->cookie = DEAD_COOKIE;
    return DRAPE_OK;
}

/* The environment changed: every surface must look again. */
static void wake_all(drape_world* world)
{
    for (uint32_t i = 0; i < world->def.surface_capacity; ++i)
        if (world->slots[i].surface) surface_wake_up(world->slots[i].surface);
}

drape_result drape_world_set_gravity(drape_world* world, const drape_real gravity[3])
{
    static const char caller[] = "drape_world_set_gravity";
    const drape_result idle = drape_world_check_idle(world, caller);
    if (idle != DRAPE_OK) return idle;
    if (!gravity || !real_all_finite(gravity, 3))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_GRAVITY_NOT_FINITE);
    if (!real_all_within(gravity, 3, DRAPE_MAX_ACCELERATION))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_ACCELERATION_RANGE);
    if (memcmp(world->gravity, gravity, sizeof world->gravity) != 0) wake_all(world);
    memcpy(world->gravity, gravity, sizeof world->gravity);
    return DRAPE_OK;
}

drape_result drape_world_set_fluid(drape_world* world, drape_real viscosity, const drape_real velocity[3])
{
    static const char caller[] = "drape_world_set_fluid";
    const drape_result idle = drape_world_check_idle(world, caller);
    if (idle != DRAPE_OK) return idle;
    if (!velocity || !real_all_finite(velocity, 3) || !real_is_finite(viscosity) || viscosity < 0 ||
        !real_all_within(velocity, 3, DRAPE_MAX_VELOCITY))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_ENVIRONMENT);
    if (world->fluid_viscosity != viscosity || memcmp(world->fluid_velocity, velocity, sizeof world->fluid_velocity) != 0)
        wake_all(world);
    world->fluid_viscosity = viscosity;
    memcpy(world->fluid_velocity, velocity, sizeof world->fluid_velocity);
    return DRAPE_OK;
}

drape_result drape_world_get_counters(const drape_world* world, drape_world_counters* counters)
{
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
    if (!counters)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, "drape_world_get_counters", DRAPE_MESSAGE_NULL_ARGUMENT);
    memset(counters, 0, sizeof *counters);
    counters->surface_count = world->surface_count;
    counters->node_count = world->node_count;
    counters->constraint_count = world->constraints.used;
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
    if (world->colliders.count > 0) e |= EFFECT_CONTACT;
    return e;
}

/* ---- surfaces and handles ---- */

surface* drape_world_resolve(const drape_world* world, drape_surface_id id, const char* caller)
{
    if (!drape_world_is_live(world)) return NULL;
    if (id.index1 == 0 || id.index1 > world->def.surface_capacity || id.world_tag != world->tag) {
        drape_world_fail(world, DRAPE_ERROR_INVALID_HANDLE, caller, DRAPE_MESSAGE_HANDLE_NULL_OR_FOREIGN);
        return NULL;
    }
    const surface_slot* slot = &world->slots[id.index1 - 1];
    if (!slot->surface || slot->generation != id.generation) {
        drape_world_fail(world, DRAPE_ERROR_INVALID_HANDLE, caller, DRAPE_MESSAGE_HANDLE_STALE);
        return NULL;
    }
    return slot->surface;
}

int32_t drape_world_next_slot(const drape_world* world)
{
    DRAPE_ASSERT(world->free_slot <= world->def.surface_capacity);
    return world->free_slot ? (int32_t)world->free_slot - 1 : -1;
}

void drape_world_take_slot(drape_world* world, int32_t slot_index, surface* s, drape_surface_id* out_surface)
{
    DRAPE_ASSERT(slot_index >= 0 && (uint32_t)slot_index + 1 == world->free_slot);
    surface_slot* slot = &world->slots[slot_index];
    DRAPE_ASSERT(slot->surface == NULL && slot->generation != 0 && slot->generation != SLOT_LAST_GENERATION);
    world->free_slot = slot->next_free;
    if (slot->generation > world->last_generation) world->last_generation = slot->generation;
    slot->surface = s;
    slot->next_free = 0;
    world->surface_count += 1;
    world->node_count += (uint32_t)s->count;
    out_surface->index1 = (uint32_t)slot_index + 1;
    out_surface->generation = slot->generation;
    out_surface->world_tag = world->tag;
}

void drape_world_release_slot(drape_world* world, drape_surface_id id)
{
    DRAPE_ASSERT(id.index1 >= 1 && id.index1 <= world->def.surface_capacity);
    surface_slot* slot = &world->slots[id.index1 - 1];
    DRAPE_ASSERT(slot->surface != NULL && slot->generation == id.generation && slot->next_free == 0);
    DRAPE_ASSERT(world->surface_count >= 1 && world->node_count >= (uint32_t)slot->surface->count);
    world->node_count -= (uint32_t)slot->surface->count;
    world->surface_count -= 1;
    slot->surface = NULL;
    slot->generation += 1;
    if (slot->generation == SLOT_LAST_GENERATION) {
        /* Retired: a wrapped generation would bring stale handles back to life. */
        world->retired_slots += 1;
        return;
    }
    slot->next_free = world->free_slot;
    world->free_slot = id.index1;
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
    DRAPE_ASSERT(begin >= 0 && begin <= end && (uint32_t)end <= work->world->def.surface_capacity);
    for (int32_t i = begin; i < end; ++i) {
        surface* s = work->world->slots[i].surface;
        if (s && s->band_count < WORLD_PARALLEL_BANDS) s->last_result = drape_step_surface(work->world, s, work->dt, 0);
    }
}

drape_result drape_world_step(drape_world* world, drape_real dt)
{
    static const char caller[] = "drape_world_step";
    const drape_result idle = drape_world_check_idle(world, caller);
    if (idle != DRAPE_OK) return idle;
    if (!real_is_finite(dt) || dt <= 0)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_TIME_STEP);
    world->busy = 1;
    const int32_t slots = (int32_t)world->def.surface_capacity;
    world_step_work work;
    work.world = world;
    work.dt = dt;
    drape_colliders_begin_step(world, (double)dt);
    if (world->def.enqueue_task) {
        void* token = world->def.enqueue_task(step_small_surfaces, slots, 1, &work, world->def.task_user);
        if (token) world->def.finish_task(token, world->def.task_user);
    } else {
        step_small_surfaces(0, slots, 0, &work);
    }
    drape_result result = DRAPE_OK;
    drape_message failure = DRAPE_MESSAGE_UNSTABLE;
    for (int32_t i = 0; i < slots; ++i) {
        surface* s = world->slots[i].surface;
        if (!s) continue;
        DRAPE_ASSERT(s->band_count >= 1);
        if (s->band_count >= WORLD_PARALLEL_BANDS) s->last_result = drape_step_surface(world, s, dt, 1);
        if (s->last_result != DRAPE_OK && result == DRAPE_OK) {
            result = s->last_result;
            failure = (drape_message)s->last_failure;
        }
    }
    /* A failed surface keeps its state, so the colliders keep theirs: the step can be retried
     * with the same poses (a surface that advanced meanwhile sees that step's motion again). */
    if (result == DRAPE_OK) drape_colliders_end_step(world);
    world->busy = 0;
    /* The one failure a step has (src/step.c), recorded now that the step is over. */
    if (result == DRAPE_ERROR_UNSTABLE) record_message(world, caller, failure);
    return result;
}
