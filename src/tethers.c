/* Tethers: the rest geodesic distances to the nearest pin (a multi-source Dijkstra with a binary
 * heap in the surface's own arrays) and the one-sided limit they set (src/tethers.h). */
#include "tethers.h"

#include "check.h"
#include "memory.h"
#include "scheme.h"

#include <math.h>
#include <string.h>

size_t drape_tethers_bytes(int32_t count, int32_t bands)
{
    const size_t n = (size_t)count;
    return memory_align(sizeof(int32_t) * n) + memory_align(sizeof(drape_real) * n) + memory_align(sizeof(double) * n) +
           2 * memory_align(sizeof(int32_t) * n) + memory_align(sizeof(double) * (size_t)bands);
}

/* With m, n >= 3 and bands = ceil(n / 16): 8 bands <= n / 2 + 8 <= count + 8, one byte a node plus a fixed part. */
size_t drape_tethers_bytes_fixed(void) { return 6 * MEMORY_ALIGN + sizeof(double); }

size_t drape_tethers_bytes_per_node(void) { return 3 * sizeof(int32_t) + sizeof(drape_real) + sizeof(double) + 1; }

void drape_tethers_layout(surface* s, unsigned char* cursor)
{
    const size_t n = (size_t)s->count;
    s->tether_anchor = (int32_t*)(void*)cursor;
    cursor += memory_align(sizeof(int32_t) * n);
    s->tether_limit = (drape_real*)(void*)cursor;
    cursor += memory_align(sizeof(drape_real) * n);
    s->tether_distance = (double*)(void*)cursor;
    cursor += memory_align(sizeof(double) * n);
    s->tether_heap = (int32_t*)(void*)cursor;
    cursor += memory_align(sizeof(int32_t) * n);
    s->tether_slot = (int32_t*)(void*)cursor;
    cursor += memory_align(sizeof(int32_t) * n);
    s->tether_work = (double*)(void*)cursor;
}

/* ---- the binary heap of node indices, ordered by (distance, index) ---- */

typedef struct heap {
    int32_t* node;      ///< heap order
    int32_t* slot;      ///< slot of each node in node[], -1 when not in the heap
    const double* key;  ///< the tentative distances
    int32_t size;
} heap;

static int heap_less(const heap* h, int32_t a, int32_t b)
{
    return h->key[a] < h->key[b] || (h->key[a] == h->key[b] && a < b);
}

static void heap_place(heap* h, int32_t at, int32_t node)
{
    h->node[at] = node;
    h->slot[node] = at;
}

static void heap_up(heap* h, int32_t at)
{
    const int32_t node = h->node[at];
    while (at > 0) {
        const int32_t parent = (at - 1) / 2;
        if (!heap_less(h, node, h->node[parent])) break;
        heap_place(h, at, h->node[parent]);
        at = parent;
    }
    heap_place(h, at, node);
}

static void heap_down(heap* h, int32_t at)
{
    const int32_t node = h->node[at];
    for (;;) {
        int32_t child = 2 * at + 1;
        if (child >= h->size) break;
        if (child + 1 < h->size && heap_less(h, h->node[child + 1], h->node[child])) child += 1;
        if (!heap_less(h, h->node[child], node)) break;
        heap_place(h, at, h->node[child]);
        at = child;
    }
    heap_place(h, at, node);
}

static int32_t heap_pop(heap* h)
{
    const int32_t top = h->node[0];
    h->slot[top] = -1;
    h->size -= 1;
    if (h->size > 0) {
        heap_place(h, 0, h->node[h->size]);
        heap_down(h, 0);
    }
    return top;
}

/* A node enters with its key or moves up after its key decreased. */
static void heap_push_or_raise(heap* h, int32_t node)
{
    if (h->slot[node] < 0) {
        h->size += 1;
        heap_place(h, h->size - 1, node);
    }
    heap_up(h, h->slot[node]);
}

/* ---- distances ---- */

/* Whether a pin's active state at this iteration differs from the previous one. */
static int pins_changed(const drape_world* world, const surface* s)
{
    if (s->tethers_dirty) return 1;
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c))
        if (c->from == s->iteration || c->until == s->iteration) return 1;
    return 0;
}

static double rest_chord(const surface* s, int32_t a, int32_t b)
{
    const double dx = (double)s->rx[a] - (double)s->rx[b], dy = (double)s->ry[a] - (double)s->ry[b],
                 dz = (double)s->rz[a] - (double)s->rz[b];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

void drape_tethers_prepare(const drape_world* world, surface* s)
{
    /* EFFECT_TETHERS only with def.tethers, which is what lays the arrays out. */
    DRAPE_ASSERT(s->tethers && s->tether_anchor != NULL);
    if (!pins_changed(world, s)) return;
    s->tethers_dirty = 0;
    const int32_t m = s->m, n = s->n, count = s->count;
    double* distance = s->tether_distance;
    int32_t* anchor = s->tether_anchor;
    heap h;
    h.node = s->tether_heap;
    h.slot = s->tether_slot;
    h.key = distance;
    h.size = 0;
    for (int32_t i = 0; i < count; ++i) {
        distance[i] = HUGE_VAL;
        anchor[i] = -1;
        h.slot[i] = -1;
    }
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c)) {
        if (!drape_constraint_active(c, s->iteration) || distance[c->node] == 0) continue;
        distance[c->node] = 0;
        anchor[c->node] = c->node;
        heap_push_or_raise(&h, c->node);
    }
    /* The 3 x 3 block and the knight moves. */
    static const int32_t dk[16] = {1, -1, 0, 0, 1, 1, -1, -1, 2, 2, -2, -2, 1, 1, -1, -1};
    static const int32_t dl[16] = {0, 0, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 2, -2, 2, -2};
    while (h.size > 0) {
        const int32_t i = heap_pop(&h);
        const int32_t k = i % m, l = i / m;
        for (int e = 0; e < 16; ++e) {
            const int32_t kk = k + dk[e], ll = l + dl[e];
            if (kk < 0 || kk >= m || ll < 0 || ll >= n) continue;
            const int32_t j = kk + m * ll;
            const double through = distance[i] + rest_chord(s, i, j);
            if (through < distance[j]) {
                distance[j] = through;
                anchor[j] = anchor[i];
                heap_push_or_raise(&h, j);
            }
        }
    }
    /* Pinned nodes are anchors, not tethered; a limit rounded to drape_real is raised by a relative
     * 1e-6 so that rounding never puts a node at rest past it. */
    int32_t tethered = 0;
    for (int32_t i = 0; i < count; ++i) {
        if (anchor[i] == i || anchor[i] < 0) {
            anchor[i] = -1;
            s->tether_limit[i] = 0;
            continue;
        }
        s->tether_limit[i] = (drape_real)(distance[i] * (1 + 1e-6));
        tethered += 1;
    }
    s->tethered_nodes = tethered;
}

double drape_tethers_project(surface* s, int32_t first, int32_t last, drape_real h)
{
    double work = 0;
    DRAPE_ASSERT(s->tether_anchor != NULL && first >= 0 && first <= last && last <= s->count);
    const int32_t* anchor = s->tether_anchor;
    const drape_real* limit = s->tether_limit;
    const drape_real inv_h = 1 / h;
    const int half_step = surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY);
    const int solved_velocity = surface_scheme_has(s, SCHEME_SOLVE_OWNS_VELOCITY);
    for (int32_t i = first; i < last; ++i) {
        const int32_t a = anchor[i];
        if (a < 0) continue;
        const drape_real dx = s->x[i] - s->x[a], dy = s->y[i] - s->y[a], dz = s->z[i] - s->z[a];
        const drape_real d2 = dx * dx + dy * dy + dz * dz, l = limit[i];
        if (d2 <= l * l) continue; /* one-sided: a node within its limit is not touched */
        /* Just inside the sphere (by a relative 1e-6), so that rounding does not leave it outside. */
        const drape_real scale = l * (drape_real)0.999999 / real_sqrt(d2);
        const drape_real px = s->x[a] + dx * scale, py = s->y[a] + dy * scale, pz = s->z[a] + dz * scale;
        if (solved_velocity) {
            /* Backward Euler's velocity is the solve's: the node keeps it but for its speed away
             * from its anchor (a perfectly inelastic limit). Giving it the correction over h too, as
             * below, turned what a loose solve left past the limit into speed towards the anchor:
             * one Newton step a frame with CG to 50 % made the tethered square gain 3.6 swings of
             * energy in 2 s. */
            const drape_real inv_d = 1 / real_sqrt(d2), ux = dx * inv_d, uy = dy * inv_d, uz = dz * inv_d;
            const drape_real away = (s->vx[i] - s->vx[a]) * ux + (s->vy[i] - s->vy[a]) * uy + (s->vz[i] - s->vz[a]) * uz;
            s->x[i] = px;
            s->y[i] = py;
            s->z[i] = pz;
            if (away > 0) {
                const drape_real along = s->vx[i] * ux + s->vy[i] * uy + s->vz[i] * uz;
                /* Kinetic energy changes by m (away^2 / 2 - away along): a gain where the anchor runs ahead. */
                const double gain = (double)away * ((double)away - 2 * (double)along);
                if (gain > 0) work += 0.5 * gain / (double)s->inv_mass[i];
                s->vx[i] -= away * ux;
                s->vy[i] -= away * uy;
                s->vz[i] -= away * uz;
            }
            continue;
        }
        const drape_real cx = (px - s->x[i]) * inv_h, cy = (py - s->y[i]) * inv_h, cz = (pz - s->z[i]) * inv_h;
        /* The kinetic energy the correction adds (a tether dragged by a moving pin does work). */
        const double gain = (double)(2 * (s->vx[i] * cx + s->vy[i] * cy + s->vz[i] * cz) + cx * cx + cy * cy + cz * cz);
        if (gain > 0) work += 0.5 * gain / (double)s->inv_mass[i];
        s->x[i] = px;
        s->y[i] = py;
        s->z[i] = pz;
        s->vx[i] += cx;
        s->vy[i] += cy;
        s->vz[i] += cz;
        if (half_step) {
            s->wx[i] += cx;
            s->wy[i] += cy;
            s->wz[i] += cz;
        }
    }
    return work;
}
