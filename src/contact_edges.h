/* Contact of a surface's grid edges with colliders: a collider thinner than the grid spacing (a rod,
 * a rail, a box's edge) that would pass between two nodes without either coming within thickness.
 *
 * Method: after the nodes' contact of a substep (src/contact.h), for every grid edge of the
 * triangulation (each cell's edges along k and l and its diagonal [k, l]-[k+1, l+1]) and every
 * collider thin enough to hide inside an edge whose nodes keep thickness from it (a rod, a rail, a
 * small ball: about the grid spacing or less; a larger one meets the nodes first, and a plane
 * cannot take an edge without one of its nodes):
 * - the edge's motion over the substep is followed in stages (its nodes' starts seen from the
 *   collider at the substep's end, src/contact.h; at most CONTACT_EDGE_STAGES, so that no node
 *   moves more than the collider's smallest size between two), and the first stage at which the
 *   edge lies inside the collider itself gives the contact: the tangent plane at the edge's nearest
 *   point one stage before (the side it came from: a convex collider lies behind that plane), and
 *   that point's place t along the edge;
 * - projection: the edge's point at t moves out to thickness in front of that plane, its two nodes
 *   along the normal with weights (1 - t) and t over their inverse masses (the least mass-weighted
 *   change that does it);
 * - velocity: the point's velocity relative to the collider loses its part into the collider, and
 *   its tangential part obeys Coulomb with the collider's friction, shared the same way.
 * Only an edge that enters the collider acts: a cloth that drapes a collider with its nodes at
 * thickness (whose chords stay outside it) keeps exactly what the nodes' contact gives, and an edge
 * whose nodes could not have come near (the distance is 1-Lipschitz) costs two distances. The edges
 * run in grid order on the calling thread (an edge moves nodes of two rows). */
#ifndef DRAPE_CONTACT_EDGES_H
#define DRAPE_CONTACT_EDGES_H

#include "contact.h"

/// Most stages of an edge's motion over one substep.
#define CONTACT_EDGE_STAGES 8

/// 1 if the world has a collider thin enough to hide inside one of s's edges (a sphere, a capsule
/// or a box no larger than about the grid spacing): only then are the edges tested.
int drape_contact_edges_wanted(const struct drape_world* world, const surface* s);

/// The edges' hook: after drape_contact_apply on every node of the substep, pushes every grid edge
/// that entered a collider back out and filters its velocity. Returns a bound of the kinetic energy
/// moving colliders may have added (for the guard's budget).
double drape_contact_edges_apply(const struct drape_world* world, surface* s, const contact_substep* substep);

#endif
