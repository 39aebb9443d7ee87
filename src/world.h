/* The world: capacities, environment, surface slots with generations, the constraint records
 * and the block pool, all inside the caller's memory block. */
#ifndef DRAPE_WORLD_H
#define DRAPE_WORLD_H

#include "memory.h"
#include "surface.h"

/// One pin or point-force record; records of a surface form a singly linked list.
typedef struct constraint_record {
    int32_t node;         ///< k + m l
    int32_t has_target;
    int64_t from, until;  ///< until < 0: forever
    drape_real value[3];  ///< target position of a pin, or the force
    uint32_t next;        ///< next record + 1 in its list (or in the free list), 0 ends it
    uint32_t pad;
} constraint_record;

typedef struct surface_slot {
    surface* surface;     ///< NULL when free
    uint16_t generation;  ///< of the live surface, or of the next one
    uint16_t pad;
    uint32_t next_free;   ///< next free slot + 1
} surface_slot;

struct drape_world {
    uint32_t cookie;
    uint16_t tag;
    uint16_t pad;
    drape_world_def def;
    drape_real gravity[3];
    drape_real fluid_viscosity;
    drape_real fluid_velocity[3];
    uint32_t surface_count, node_count, constraint_count;
    uint32_t free_slot;       ///< first free slot + 1
    uint32_t free_constraint; ///< first free record + 1
    uint32_t model_flags;     ///< kernel flags every force pass adds (MODEL_WIDE)
    surface_slot* slots;
    constraint_record* constraints;
    memory_pool pool;
    size_t bytes;
};

/// Marks defs made by the drape_default_* functions (their internal_value).
#define DEF_COOKIE 0x64656631u

/// Effects that the environment adds to every surface.
uint32_t drape_world_environment_effects(const drape_world* world);

/// The live surface behind a handle, or NULL (and logs) for a null, stale or foreign one.
surface* drape_world_resolve(const drape_world* world, drape_surface_id id, const char* caller);

/// Logs message (prefixed with the caller's name) as an error and returns result.
drape_result drape_world_fail(const drape_world* world, drape_result result, const char* caller, const char* message);

/// 1 if world is a live world made by drape_world_create.
int drape_world_is_live(const drape_world* world);

#endif
