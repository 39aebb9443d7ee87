/* Tethers (DESIGN.md section 8; Kim, Chentanez and Mueller-Fischer 2012, "Long range attachments"):
 * each free node keeps within its rest geodesic distance, along the grid, of its nearest active pin.
 *
 * The distances. A multi-source Dijkstra over the rest grid, from every node an active pin holds,
 * along 16 neighbours of each node (the 8 of its 3 x 3 block and the 8 knight moves), each edge as
 * long as the rest chord between its nodes. A path of chords lies on a flat rest sheet and is at
 * least the straight line, so the limit is an upper bound of the rest geodesic: on a flat sheet
 * it is within 2.7 % of it (the knight-move graph's worst direction) and never below the rest
 * distance, so the tethers never act on a sheet at rest. Ties go to the lower node index, so the
 * result does not depend on anything but the grid and the pins. Recomputed when pins change: one is
 * added or cleared, or an active interval starts or ends at the step's iteration; not every step.
 *
 * The limit. After every substep's update and pins, a node farther than its limit from its anchor
 * (the pinned node its path started from, wherever that pin now holds it, moving pins included) is
 * put back on the sphere of that radius, and its velocity (and Verlet's w) gains the correction over
 * the substep, so that position and velocity stay consistent. A node within its limit is not
 * touched. The pass reads only pinned nodes and writes only its band's free nodes, so bands run in
 * parallel with results independent of the thread count.
 *
 * The implicit integrator holds tethers as a stiff one-sided term inside its solve (src/implicit.c)
 * and calls drape_tethers_project after it for what the solve left past a limit; there the node
 * keeps the solve's velocity but for its speed away from the anchor (an inelastic limit), since a
 * correction over h would turn an unconverged solve's overshoot into energy. */
#ifndef DRAPE_TETHERS_H
#define DRAPE_TETHERS_H

#include "world.h"

/// Bytes of the tether arrays of a surface of count nodes: anchors, limits and the search's scratch.
size_t drape_tethers_bytes(int32_t count, int32_t bands);
/// Upper bound of drape_tethers_bytes: fixed part and per node.
size_t drape_tethers_bytes_fixed(void);
size_t drape_tethers_bytes_per_node(void);

/// Points the surface's tether arrays at cursor (drape_tethers_bytes(s->count, s->band_count) bytes, aligned).
void drape_tethers_layout(surface* s, unsigned char* cursor);

/// Recomputes anchors and limits when the pins changed since the last computation (or a pin's
/// interval starts or ends at the surface's iteration); else does nothing.
void drape_tethers_prepare(const drape_world* world, surface* s);

/// The limit on nodes [first, last) after a substep of length h; returns the kinetic energy its
/// corrections added (the guard's budget counts it as a source, like the moving pins' work). The
/// velocity gains the correction over h, or, for the implicit integrator, loses its speed away
/// from the anchor.
double drape_tethers_project(surface* s, int32_t first, int32_t last, drape_real h);

#endif
