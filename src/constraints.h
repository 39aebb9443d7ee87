/* Constraint records: the pins and point forces of every surface, in one array of the world's
 * memory with a free list. This file owns them: only its functions link, unlink or rewrite
 * records; everything else reads them through constraints_first / constraints_next. */
#ifndef DRAPE_CONSTRAINTS_H
#define DRAPE_CONSTRAINTS_H

#include "real.h"

/// One pin or point-force record; the records of one list are linked in the order they were added.
typedef struct constraint_record {
    int32_t node;         ///< k + m l
    int32_t has_target;
    int64_t from, until;  ///< until < 0: forever
    drape_real value[3];  ///< target position of a pin (local coordinates), or the force
    /* Moving pins (drape_surface_set_pin_targets): during a step the node goes from start to value. */
    drape_real start[3];  ///< a pin's target at the start of the next step (rest position when it has none)
    double work;          ///< bound of the work the moving pin did over the step's substeps (for the guard)
    uint32_t moving;      ///< 1 while value differs from start (a target set since the last step)
    uint32_t next;        ///< next record + 1 in its list (or in the free list), 0 ends it
    uint32_t live;        ///< 1 while the record is in a surface's list, 0 in the free list
} constraint_record;

/// A surface's pins, or its forces.
typedef struct constraint_list {
    uint32_t head, tail;  ///< first and last record + 1, 0 for none
    int32_t count;
} constraint_list;

/// The world's records and their free list.
typedef struct constraint_store {
    constraint_record* records;
    uint32_t capacity;
    uint32_t free_head;   ///< first free record + 1, 0 when every record is in use
    uint32_t used;
} constraint_store;

/// Starts a store over capacity records, all free.
void drape_constraints_init(constraint_store* store, constraint_record* records, uint32_t capacity);

/// Appends a record (zeroed but for its links) to list; NULL when the store is full.
constraint_record* drape_constraints_append(constraint_store* store, constraint_list* list);

/// Gives every record of list back to the store and empties the list.
void drape_constraints_release(constraint_store* store, constraint_list* list);

/// Moves the target of every pin of list that has one: target <- R target + t (R row-major).
void drape_constraints_move_targets(constraint_store* store, constraint_list* list, const drape_real rotation[9],
                                    const drape_real translation[3]);

/// The first record of list, or NULL.
static inline constraint_record* drape_constraints_first(const constraint_store* store, const constraint_list* list)
{
    return list->head ? &store->records[list->head - 1] : NULL;
}

/// The record after c in its list, or NULL.
static inline constraint_record* drape_constraints_next(const constraint_store* store, const constraint_record* c)
{
    return c->next ? &store->records[c->next - 1] : NULL;
}

/// The record at position index (0-based, in the order they were added) of list, or NULL.
constraint_record* drape_constraints_at(const constraint_store* store, const constraint_list* list, int32_t index);

/// Gives a pin a new target (local coordinates) for the end of the next step; returns 1 if the pin
/// now moves (its target differs from where the next step starts it), else 0.
int drape_constraints_retarget(constraint_record* c, const drape_real target[3]);

/// Ends a step for a pin: where it was carried to is where the next step starts it.
static inline void drape_constraints_arrive(constraint_record* c)
{
    for (int a = 0; a < 3; ++a) c->start[a] = c->value[a];
    c->moving = 0;
    c->work = 0;
}

/// 1 if the record acts at this iteration: from <= iteration < until.
static inline int drape_constraint_active(const constraint_record* c, int64_t iteration)
{
    return iteration >= c->from && (c->until < 0 || iteration < c->until);
}

/// 1 if the record starts or ends after this iteration.
static inline int drape_constraint_pending(const constraint_record* c, int64_t iteration)
{
    return c->from > iteration || (c->until >= 0 && c->until > iteration);
}

#endif
