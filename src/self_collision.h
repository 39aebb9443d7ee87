/* Self-collision of a surface (docs/self-collision.md; the scene key "self_collision"): once per step, after the
 * integrator's substeps and the guard, on the surface's local positions only.
 *
 * The triangles are those of the grid's quads split along [k, l]-[k+1, l+1] (the vertex adapter's
 * default DRAPE_VERTEX_DIAGONAL_FORWARD and the OBJ export's). Grid cell [k, l] owns node [k, l],
 * the edges from it to [k+1, l], [k, l+1] and [k+1, l+1], and the quad's two triangles; its box
 * bounds its quad's nodes at the start and at the end of the step. The pass:
 * 1. Broad phase: a grid-aligned hierarchy of bounding boxes over patches of SELF_PATCH x
 *    SELF_PATCH cells (each level above merges 2 x 2 nodes), refit bottom-up every pass (no
 *    sorting, no hashing), each node also with a cone of its triangles' normals. A depth-first
 *    traversal from the root visits the pairs of cells whose boxes overlap in a fixed order, so the
 *    result does not depend on threads; in the proximity it skips a node whose cone is within
 *    SELF_CONE (a flat patch has no layers) and two adjacent nodes whose union is. The fail-safe
 *    uses the boxes only.
 * 2. Proximity (after Bridson, Fedkiw and Anderson 2002, section 7.2): for every node and triangle,
 *    and every two edges, that do not touch each other's 3 x 3 grid neighbourhood, the closest
 *    points at the start of the step give a direction n and barycentric weights; if the end
 *    positions are closer than the self-collision distance along n, the nodes move apart along n
 *    (inverse-mass weighted, held nodes do not move), the relative normal velocity stops (an
 *    inelastic contact) and the tangential one loses at most friction times that change (Coulomb).
 *    Gauss-Seidel: SELF_PASSES passes, the later ones only over cells that had a contact.
 * 3. Fail-safe: every two triangles that share no node and intersect at the end (a conservative
 *    test in double that counts touching as intersecting) while they did not at the start put
 *    their six nodes back to their start-of-step positions with their common mean velocity (zero
 *    relative velocity), and the test repeats; since the start of the step was free of
 *    intersections, this ends, at worst with the whole surface at its start (after
 *    SELF_ROLLBACK_ROUNDS rounds it goes there directly).
 *
 * When. After the accepted step, and between substeps every drape_self_collision_interval of them,
 * so that between two passes no node moves more than half the distance (a falling layer cannot
 * pass a resting one within one step of many substeps). Each pass measures from the start of the
 * step, which is free of crossings. The passes between substeps do the proximity only: a rollback
 * there would put nodes back by most of a step while their neighbours stay, and the guard would
 * take the strain for an instability; the pass after the step, past the guard, does both.
 *
 * Integrators. It changes positions and velocities (and Verlet's half-step velocity with them)
 * between substeps and after the step, so every scheme runs it the same way, the implicit one
 * included (src/step.c: after its solve, contact, pins and tethers of a substep, as for the
 * explicit schemes). A step with no pass between its substeps (one substep of a frame, as the
 * implicit and semi-implicit schemes take) whose nodes moved farther than half the distance runs
 * the final proximity in stages along the step's straight path (at most SELF_STAGES).
 *
 * Colliders and tethers. The final pass, after proximity, applies the contact's projection and
 * velocity filter once more at the step's end (src/contact.h), so that the pushes leave no node
 * within thickness of a collider, then the fail-safe, whose rollback returns nodes to the start of
 * the step. Tethers are not applied again: a push moves a node by at most about the distance.  */
#ifndef DRAPE_SELF_COLLISION_H
#define DRAPE_SELF_COLLISION_H

#include "world.h"

/// Cells along each side of a patch, the leaves of the broad phase's hierarchy.
#define SELF_PATCH 4
/// Half-angle (radians) of the normal cone within which a patch, or two adjacent ones, is taken
/// to be flat: its triangles are not tested against each other.
#define SELF_CONE 0.75
/// The cone of a region with a degenerate triangle: never flat.
#define SELF_NO_CONE 4.0
/// Gauss-Seidel passes of the proximity projection.
#define SELF_PASSES 3
/// Most stages of the final pass of a step that had no pass between its substeps.
#define SELF_STAGES 32
/// Rounds of the fail-safe's rollback before the whole surface goes back to its start.
#define SELF_ROLLBACK_ROUNDS 32
/// Work budget of each phase of a pass (the proximity's passes and stages together, the fail-safe's
/// rounds together), per node of the surface, in box tests: a popped pair of the hierarchy or a
/// tested pair of cells counts 1, a pair of cells whose boxes overlap SELF_VISIT_WORK more. The
/// piles of tests/test_self_collision.c take up to two thirds of it (docs/self-collision.md). A
/// proximity that runs out stops (fewer pushes); a fail-safe that runs out puts the whole surface
/// back to its start of the step, as after SELF_ROLLBACK_ROUNDS rounds. Either way the step is
/// counted in self_overloaded_steps and logged: a cloth knotted into a ball, or one that moved
/// across itself in one step, costs at most this, not the square of its nodes.
#define SELF_WORK_PER_NODE 32768
/// The work of testing the features of two cells whose boxes overlap, in box tests.
#define SELF_VISIT_WORK 16

/// Substeps between two passes within a step of substeps substeps of h: as many as keep the fastest
/// node (now, plus what gravity adds over the step) under half the distance, at least 1.
int32_t drape_self_collision_interval(const drape_world* world, const surface* s, drape_real h, int32_t substeps);

/// Runs the self-collision pass on a surface within (final 0: the proximity only) or at the end of its
/// step (final 1: also the fail-safe): backup[0..2] holds the positions at the start of the step (free
/// of crossings), x y z and v (and w) the current ones. Sets self_contacts and self_rollbacks.
void drape_self_collision_step(const drape_world* world, surface* s, int final);

#endif
