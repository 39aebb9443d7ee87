/* Contact between a surface's nodes and the world's colliders (the contract: docs/scenes.md, environment.colliders).
 *
 * Method: a position projection and a velocity filter after each substep's update, on the nodes
 * alone, so it works the same after any integrator (Bridson et al. 2002 apply their
 * repulsions and friction to the velocities in the same spirit). For each node within
 * thickness of a collider at the end of the substep:
 * - projection: the node moves out along the collider's outward normal to thickness. A node
 *   found inside the collider is first traced back along its relative motion over the substep
 *   (its start mapped by the collider's motion); if it entered this substep, it leaves through
 *   the face where it entered, not the nearest one, so a fast collider pushes cloth ahead of
 *   itself instead of swallowing it (swept test);
 * - velocity: relative to the collider's velocity at that point, the normal part into the
 *   collider is removed (dvn), and the tangential part obeys Coulomb: it stops when its size is
 *   at most friction * dvn (static), else it shrinks by friction * dvn (kinetic). The change of
 *   the tangential velocity also corrects this substep's tangential displacement, so a node at
 *   static rest does not creep, and a moving collider carries the cloth.
 * Broad phase: each band's bounding box against each collider's bound over the substep; a far
 * collider costs one box test per band and substep. */
#ifndef DRAPE_CONTACT_H
#define DRAPE_CONTACT_H

#include "collider.h"
#include "surface.h"

/// A collider at one instant in a surface's local frame, in drape_real.
typedef struct contact_shape {
    int32_t shape;
    int32_t moving;
    int32_t turning;
    drape_real p[3], q[3], axes[9], half[3], radius;
    drape_real origin[3];             ///< the shape's centre (the spin turns about it)
    drape_real velocity[3], spin[3];  ///< of the step
    drape_real sub_rotation[9];       ///< turning: the rotation over the substep
    drape_real sub_centre[3];         ///< turning: the centre at the substep's start
    drape_real thickness, friction;
} contact_shape;

/// The speed (m/s) at which a node that began a substep inside a collider is taken out of it, with
/// no velocity given: a cloth placed through a collider comes out over the first frames, neither
/// thrown out in one (its neighbours torn, the step refused as unstable) nor left inside. Such
/// substeps are counted (drape_surface_info.inside_steps) and said once a surface.
#define CONTACT_RELEASE_SPEED 1.0

/// Seconds after the last step that took nodes out of a collider during which the surface is
/// calmed (drape_contact_calm): the strain that taking them out stored is not thrown into motion.
#define CONTACT_RELEASE_CALM_TIME 0.25

/// Most colliders an implicit solve holds as a potential at once (the rest: the projection alone).
#define CONTACT_SET_CAPACITY 8

/// The colliders that may touch a surface over a substep, at the substep's end.
typedef struct contact_set {
    int32_t count;
    contact_shape shape[CONTACT_SET_CAPACITY];
} contact_set;

/// Where a substep lies in its world step.
typedef struct contact_substep {
    double alpha0, alpha1; ///< fractions of the step at the substep's start and end, 0 <= alpha0 < alpha1 <= 1
    drape_real h;          ///< the substep
} contact_substep;

/// The contact hook: projects nodes [first, last) of s out of every collider and filters their
/// velocities, for the state after a substep's update (x y z and v of the substep's end; Verlet's
/// w too). Any integrator calls it once per substep after its update and before the pins (the
/// implicit one after its solve; pass the nodes of one band per call to run bands in parallel:
/// it touches only those nodes). Returns a bound of the kinetic energy moving colliders may have
/// added (for the guard's budget).
double drape_contact_apply(const struct drape_world* world, surface* s, int32_t first, int32_t last,
                           const contact_substep* substep);

/// For a solve that holds contact inside itself (src/implicit.c): the colliders, at the substep's
/// end, whose bounds come within thickness + reach of the surface's nodes (at most
/// CONTACT_SET_CAPACITY, in slot order).
void drape_contact_gather(const struct drape_world* world, const surface* s, const contact_substep* substep,
                          drape_real reach, contact_set* set);

/// How far the point x lies inside thickness of the set's deepest collider (thickness - distance,
/// > 0 within), that collider's index in the set and its outward normal there; 0 (and index -1)
/// when x keeps thickness from them all. With start (the point at the substep's start, carried by
/// the collider's motion over h) inside a collider, that collider's thickness is
/// drape_contact_release_target's instead.
drape_real drape_contact_depth(const contact_set* set, const drape_real x[3], const drape_real* start, drape_real h,
                               int32_t* index, drape_real normal[3]);

/// The distance from a collider that a node which began a substep of h at start_distance < 0
/// (inside it) is taken to: thickness, or less while it has farther to go than
/// CONTACT_RELEASE_SPEED h.
drape_real drape_contact_release_target(drape_real thickness, drape_real start_distance, drape_real h);

/// The velocity of the collider's surface at x (its translation and spin over the step).
void drape_contact_velocity(const contact_shape* sh, const drape_real x[3], drape_real u[3]);

/// Collider c at the end of the substep, in s's local frame.
void drape_contact_shape_at(const surface* s, const collider* c, const contact_substep* substep, contact_shape* out);

/// Node i's position at the start of a substep of h, seen from the collider at the substep's end
/// (its motion over the substep taken out), from its end position and the velocity that moved it
/// (the half-step velocity when half_step is set: SCHEME_HALF_STEP_VELOCITY).
void drape_contact_start(const surface* s, int32_t i, const contact_shape* sh, drape_real h, int half_step, drape_real start[3]);

/// The kinetic energy of the whole of s at CONTACT_RELEASE_SPEED: what a release may put in.
double drape_contact_release_allowance(const surface* s);

/// Scales s's velocities down, if need be, to a kinetic energy of at most start_kinetic plus that
/// of the whole surface at CONTACT_RELEASE_SPEED; returns that allowance (the second term).
double drape_contact_calm(surface* s, double start_kinetic);

/// Signed distance from x to the shape's surface (negative inside) and its outward normal there.
drape_real drape_contact_distance(const contact_shape* sh, const drape_real x[3], drape_real normal[3]);

/// The point of the segment a + t (b - a), t in [0, 1], nearest the shape: t, its signed distance
/// (returned) and the outward normal there (exact for spheres and capsules, a golden-section
/// search for boxes and planes).
drape_real drape_contact_nearest_on_segment(const contact_shape* sh, const drape_real a[3], const drape_real b[3],
                                            drape_real* t, drape_real normal[3]);

/// 1 if the axis-aligned box [lo, hi] may come within pad of the shape.
int drape_contact_box_may_touch(const contact_shape* sh, const drape_real lo[3], const drape_real hi[3], drape_real pad);

/// 1 if collider c (over the current step) may come within thickness of the surface s.
int drape_contact_may_touch(const surface* s, const collider* c);

#endif
