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

/// The edges an implicit solve holds as a potential over a substep (src/implicit.c): each record
/// is an edge that came within reach of a thin collider at the substep's start, with the plane it
/// must keep thickness in front of, frozen there (the tangent plane at the edge's nearest point,
/// the point's place w along the edge); the potential is kc g^2 / 2 with
/// g = ((1 - w) x_a + w x_b) . n - offset where g < 0.
typedef struct contact_edge_set {
    int32_t count, capacity;
    int32_t* code;          ///< per record: node a times 4 plus the kind (0: b = a + 1, 1: a + m, 2: a + m + 1)
    drape_real* w;          ///< the point's place along the edge
    drape_real* normal[3];  ///< the plane's unit normal
    drape_real* offset;     ///< the plane's offset plus thickness: g >= 0 keeps thickness
    drape_real* stiffness;  ///< kc, set by the solve
    drape_real* system;     ///< h^2 kc while the record is part of the Newton system, else 0
} contact_edge_set;

/// The records of the edges of s, at the positions xn, that come within reach of a thin collider of
/// shapes (those that drape_contact_edges_wanted would test), up to the set's capacity.
void drape_contact_edges_collect(const surface* s, const contact_set* shapes, const drape_real* const xn[3],
                                 drape_real reach, contact_edge_set* set);

/// The records' energy at s's positions over the free nodes (free[i] != 0); with gradient set, adds
/// its gradient there.
double drape_contact_edges_energy(const surface* s, const contact_edge_set* set, const drape_real* free,
                                  drape_real* const gradient[3]);

/// The records' Gauss-Newton Hessian at s's positions, scaled by h^2, into their system entries
/// (active where g < 0), and its isotropic bound per node added into block (for the smoother).
void drape_contact_edges_system(const surface* s, contact_edge_set* set, drape_real h, drape_real* block);

/// out += the records' system times u, on the free nodes.
void drape_contact_edges_times(const surface* s, const contact_edge_set* set, const drape_real* free,
                               const drape_real* const u[3], drape_real* const out[3]);

/// 1 when a record outside the system has g < 0 at s's positions.
int drape_contact_edges_newly_touching(const surface* s, const contact_edge_set* set);

/// 1 if the world has a collider thin enough to hide inside one of s's edges (a sphere, a capsule
/// or a box no larger than about the grid spacing): only then are the edges tested.
int drape_contact_edges_wanted(const struct drape_world* world, const surface* s);

/// The edges' hook: after drape_contact_apply on every node of the substep, pushes every grid edge
/// that entered a collider back out and filters its velocity. Returns a bound of the kinetic energy
/// moving colliders may have added (for the guard's budget).
double drape_contact_edges_apply(const struct drape_world* world, surface* s, const contact_substep* substep);

#endif
