/* Constraint records: free list, append, release, and the pin and force defs. */
#include "constraints.h"

#include "check.h"

#include <string.h>

void drape_constraints_init(constraint_store* store, constraint_record* records, uint32_t capacity)
{
    store->records = records;
    store->capacity = capacity;
    store->used = 0;
    for (uint32_t i = 0; i < capacity; ++i) {
        memset(&records[i], 0, sizeof(constraint_record));
        records[i].next = i + 2 <= capacity ? i + 2 : 0;
    }
    store->free_head = capacity ? 1 : 0;
}

constraint_record* drape_constraints_append(constraint_store* store, constraint_list* list)
{
    if (store->free_head == 0) return NULL;
    const uint32_t r = store->free_head;
    DRAPE_ASSERT(r <= store->capacity && store->used < store->capacity);
    constraint_record* c = &store->records[r - 1];
    DRAPE_ASSERT(!c->live);
    store->free_head = c->next;
    memset(c, 0, sizeof *c);
    c->live = 1;
    /* Append, so records act in the order they were added. */
    if (list->head == 0) {
        DRAPE_ASSERT(list->tail == 0 && list->count == 0);
        list->head = r;
    } else {
        DRAPE_ASSERT(list->tail >= 1 && list->tail <= store->capacity && store->records[list->tail - 1].next == 0);
        store->records[list->tail - 1].next = r;
    }
    list->tail = r;
    list->count += 1;
    store->used += 1;
    return c;
}

void drape_constraints_release(constraint_store* store, constraint_list* list)
{
    int32_t released = 0;
    while (list->head != 0) {
        DRAPE_ASSERT(list->head <= store->capacity && released < list->count);
        constraint_record* c = &store->records[list->head - 1];
        DRAPE_ASSERT(c->live);
        const uint32_t next = c->next;
        c->live = 0;
        c->next = store->free_head;
        store->free_head = list->head;
        list->head = next;
        released += 1;
    }
    DRAPE_ASSERT(released == list->count && store->used >= (uint32_t)released);
    store->used -= (uint32_t)released;
    list->tail = 0;
    list->count = 0;
}

void drape_constraints_move_targets(constraint_store* store, constraint_list* list, const drape_real rotation[9],
                                    const drape_real translation[3])
{
    for (constraint_record* c = drape_constraints_first(store, list); c; c = drape_constraints_next(store, c)) {
        /* Where the next step starts a pin (its target, or its node's rest position, which moves the
         * same way) moves with it. */
        const drape_real e = c->start[0], f = c->start[1], g = c->start[2];
        for (int row = 0; row < 3; ++row)
            c->start[row] = rotation[3 * row] * e + rotation[3 * row + 1] * f + rotation[3 * row + 2] * g + translation[row];
        if (!c->has_target) continue;
        const drape_real a = c->value[0], b = c->value[1], d = c->value[2];
        for (int row = 0; row < 3; ++row)
            c->value[row] = rotation[3 * row] * a + rotation[3 * row + 1] * b + rotation[3 * row + 2] * d + translation[row];
    }
}

constraint_record* drape_constraints_at(const constraint_store* store, const constraint_list* list, int32_t index)
{
    if (index < 0 || index >= list->count) return NULL;
    constraint_record* c = drape_constraints_first(store, list);
    for (int32_t i = 0; i < index && c; ++i) c = drape_constraints_next(store, c);
    DRAPE_ASSERT(c != NULL);
    return c;
}

int drape_constraints_retarget(constraint_record* c, const drape_real target[3])
{
    c->has_target = 1;
    int moving = 0;
    for (int a = 0; a < 3; ++a) {
        c->value[a] = target[a];
        moving |= c->value[a] != c->start[a];
    }
    c->moving = (uint32_t)moving;
    return moving;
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
