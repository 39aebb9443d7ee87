/* The implicit integrator: backward Euler of the whole model, as the minimisation of the
 * incremental potential by Newton steps on the exact gradient, a positive-definite part of the
 * Hessian, a backtracking line search and a multigrid-preconditioned conjugate-gradient solve
 * (docs/implicit.md). */
#ifndef DRAPE_IMPLICIT_H
#define DRAPE_IMPLICIT_H

#include "contact_edges.h"
#include "scheme.h"

/// Most grid levels of the multigrid hierarchy (a 65536-node side needs 16).
#define IMPLICIT_MAX_LEVELS 17

/// One level of the hierarchy: level 0 is the surface's own grid, level L + 1 takes every other
/// node of level L along each side (and the last one). Its operator is the Newton system
/// A = D + h^2 K + F rediscretised on the level: D = mass + h damping (scalar per node), K the
/// Gauss-Newton stiffness with the frozen tangents, normals and tensions, F = h nu A n n^T; on
/// level 0 with tethers, T = h^2 kt ((1 - L/d) I + (L/d) t t^T) for a node past its limit (its
/// isotropic part in D, so that the coarse levels see it too).
typedef struct implicit_level {
    int32_t m, n, count;
    struct surface* fine;               ///< level 0: its surface; else NULL
    struct surface* owner;              ///< the surface (whose stress, force and scratch arrays every level borrows)
    drape_real inv_h1, inv_h2;
    drape_real *area1, *area2, *w1, *w2, *w11, *w22; ///< per column / row, as in the surface
    drape_real *a1[3], *a2[3], *nn[3];  ///< frozen tangents and unit normal (0 where degenerate)
    drape_real *t1, *t2;                ///< tension terms per unit area: 4 Phi max(eps, 0)
    drape_real *diag;                   ///< mass + h damping A
    drape_real *fluid;                  ///< h nu A (the fluid's n n^T weight)
    drape_real *free;                   ///< 1 for a free node, 0 for a held one
    drape_real *inv_block[6];           ///< inverse 3x3 diagonal block (xx xy xz yy yz zz), 0 where held
    drape_real *u[3], *b[3], *r[3];     ///< V-cycle: correction, right-hand side, residual
    int32_t tethered;                   ///< level 0: 1 while tether terms are part of the system
    drape_real *tether_k, *tether_dir[3]; ///< level 0 only (NULL on coarse ones): h^2 kt L / d along the
                                          ///< unit tether direction of a node past its limit, else 0
    int32_t contacting;                   ///< level 0: 1 while contact terms are part of the system
    int32_t edged;                        ///< level 0: 1 while edge contact terms are (src/contact_edges.h)
    drape_real *contact_k, *contact_dir[3]; ///< level 0 only: h^2 (kc - kf) along the outward normal of a
                                            ///< node within thickness of a collider, else 0 (kf: friction)
    drape_real *contact_grip, *contact_u[3]; ///< level 0 only: friction times the normal force (N) of the
                                             ///< node's contact, lagged from the iterate, and the collider's velocity there
} implicit_level;

/// The solver's memory, inside the surface's block (only for implicit surfaces).
typedef struct implicit_state {
    int32_t level_count;
    uint32_t wide;       ///< MODEL_WIDE when the force kernels run their AVX2 copy
    struct surface* owner; ///< the surface whose block holds this (set again when the block moves)
    implicit_level level[IMPLICIT_MAX_LEVELS];
    drape_real *xn[3], *vn[3]; ///< the state at the start of the substep
    drape_real *xk[3];   ///< the accepted Newton iterate (the line search moves x, y, z)
    drape_real *fext[3]; ///< gravity, point forces and the custom effect's forces, fixed over the step
    drape_real *grad[3]; ///< gradient of the incremental potential at the iterate
    drape_real *ap[3];   ///< CG: the system times the search direction
    drape_real *xbar[3], *vbar[3]; ///< BDF2: (4 x_n - x_n-1) / 3 and (4 v_n - v_n-1) / 3
    drape_real *bx[3], *bv[3]; ///< the base of the substep's solve: xn, vn (backward Euler) or xbar, vbar (BDF2)
    drape_real hs;             ///< the solve's step: h (backward Euler) or 2 h / 3 (BDF2)
    int32_t bdf2;              ///< 1 while the substep runs BDF2 (the scheme asks for it and the history is valid)
    int32_t history;           ///< 1 when xn, vn hold the previous substep's start, of length history_h
    drape_real history_h;
    double internal_start; ///< the internal energy at the start of the substep
    int32_t extrapolate;   ///< 1 after a converged substep: the next starts at constant acceleration
    contact_set contacts;  ///< the colliders the substep's solve holds as a potential (docs/colliders.md)
    contact_edge_set edges; ///< the grid edges it holds against thin colliders (src/contact_edges.h)
    double contact_work;    ///< a bound of the kinetic energy moving colliders gave the free nodes within the last solve
    drape_real* edge_block; ///< per node: the edges' isotropic bound for the smoother's blocks
} implicit_state;

/// Bytes of the solver's arrays for an m x n grid.
size_t drape_implicit_bytes(int32_t m, int32_t n);
/// Bounds of drape_implicit_bytes: fixed + per_node * m n for every m, n >= 3.
size_t drape_implicit_bytes_fixed(void);
size_t drape_implicit_bytes_per_node(void);
/// Lays the solver out at cursor (aligned) for s; returns the bytes taken (drape_implicit_bytes).
size_t drape_implicit_layout(surface* s, unsigned char* cursor);

/// Fills the levels' spacings and edge weights once the surface's spacing is known.
void drape_implicit_init(surface* s);

/// First half of a substep, after the stress pass of the state at t (its internal energy in
/// sub->internal, its normals): keeps that state and the constant external forces; leaves fx, fy,
/// fz zero for a custom effect's forces phase.
void drape_implicit_begin(const scheme_substep* sub);

/// Second half: Newton on the incremental potential, then v = (x - x(t)) / h. Records the Newton
/// and CG iterations and residuals; counts and logs a step that did not reach newton_tolerance.
/// substep places it in the world step (for the colliders' poses at its end).
void drape_implicit_finish(drape_world* world, surface* s, uint32_t effects, uint32_t flags, drape_real h, int parallel,
                           const contact_substep* substep);

/// For tests: with the coefficients frozen at the current positions (pins ignored, no mass),
/// out = K u for the Gauss-Newton stiffness K of the implicit solver, by the fine level's
/// two-pass product (scattered 0) or by the node-by-node scatter of the coarse levels (1).
/// Uses the solver's, stress and force arrays.
void drape_implicit_stiffness_times(const drape_world* world, surface* s, uint32_t effects, const drape_real* const u[3],
                                    drape_real* const out[3], int scattered);

/// For tests: with the coefficients frozen at the current positions (pins ignored, unit masses, no
/// damping, fluid or tethers), the inverses of the 3x3 diagonal blocks of I + K that the smoother
/// uses on the fine level, into out (xx xy xz yy yz zz, one entry a node each).
void drape_implicit_block_inverses(surface* s, uint32_t effects, drape_real* const out[6]);

#endif
