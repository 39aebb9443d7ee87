/* Time-integration schemes behind one interface. A scheme is a descriptor: the traits the shared
 * phases of the step read (src/step.c, contact, tethers, pins, self-collision, the guard) instead
 * of asking which integrator runs, its memory in the surface's block, and the few hooks that
 * advance the state. The table indexed by DRAPE_INTEGRATOR_* (src/scheme.c) is the one place that
 * maps an integrator to its scheme: a new integrator is one row there and a file of its own. */
#ifndef DRAPE_SCHEME_H
#define DRAPE_SCHEME_H

#include "contact.h"
#include "world.h"

/// What the shared phases need to know of a scheme.
enum scheme_trait {
    SCHEME_BAND_LOCAL = 1u << 0,        ///< advances each node from its own force alone (advance_band): the update
                                        ///< fuses into the gather pass, band by band
    SCHEME_FORCES_AT_T = 1u << 1,       ///< advances from every force at the state at t in fx fy fz: the step gathers
                                        ///< them first (without it, begin takes the external forces itself)
    SCHEME_HALF_STEP_VELOCITY = 1u << 2, ///< keeps the half-step velocity w, which every projection of v moves too and
                                         ///< the guard keeps (valid once s->verlet_started)
    SCHEME_SOLVE_OWNS_VELOCITY = 1u << 3, ///< v is the solve's: a position projection (tethers) keeps it but for the
                                          ///< speed away from the limit, instead of adding its correction over h
    SCHEME_PINS_AHEAD = 1u << 4,        ///< held nodes go to their end of the substep before the advance (and the
                                        ///< moving pins' work is bounded by the impulse they gave)
    SCHEME_EXPLICIT_LIMIT = 1u << 5,    ///< stable only below the explicit time step: "auto" substeps follow it; without
                                        ///< it the scheme is solved (one substep, the strain limit applies)
    SCHEME_ENERGY_EACH_SUBSTEP = 1u << 6 ///< needs the internal energy at the start of every substep (begin's internal)
};

/// What a scheme's hooks get for one substep.
typedef struct scheme_substep {
    drape_world* world;      ///< the surface's world
    surface* s;              ///< the surface
    uint32_t effects;        ///< the step's effects (surface_effect bits)
    uint32_t flags;          ///< the step's MODEL_* kernel flags
    drape_real h;            ///< the substep
    int parallel;            ///< bands may go through the world's task callbacks
    contact_substep contact; ///< where the substep lies in the step
    double internal;         ///< the internal energy at the start of the substep (with SCHEME_ENERGY_EACH_SUBSTEP)
    double* work;            ///< the advance adds the work bounds of what it moved there (moving colliders held in a solve)
} scheme_substep;

/// One scheme. Hooks a scheme does not need are NULL.
typedef struct drape_scheme {
    uint32_t traits;           ///< scheme_trait bits
    drape_real longest_substep; ///< a substep longer than this (s) is warned about once a surface; 0: never
    /// Bytes of the scheme's own arrays in an m x n surface's block.
    size_t (*bytes)(int32_t m, int32_t n);
    /// The bound of bytes over every shape: bytes_fixed() + bytes_per_node() * m n.
    size_t (*bytes_fixed)(void);
    /// The per-node part of that bound.
    size_t (*bytes_per_node)(void);
    /// Lays the scheme's arrays out at cursor for s; returns the bytes taken.
    size_t (*layout)(surface* s, unsigned char* cursor);
    /// Fills the scheme's state once the surface's rest state is known.
    void (*init)(surface* s);
    /// The scheme's objection to a valid def's settings, or DRAPE_MESSAGE_NONE.
    drape_message (*def_problem)(const drape_surface_def* def);
    /// Before the forces of a substep: the state at t (after the stress pass of the state at t).
    void (*begin)(const scheme_substep* sub);
    /// The update of the whole surface over the substep.
    void (*advance)(const scheme_substep* sub);
    /// SCHEME_BAND_LOCAL: the update of nodes [first, last) (wide: MODEL_WIDE, its AVX2 copy).
    void (*advance_band)(surface* s, drape_real h, uint32_t wide, int32_t first, int32_t last);
} drape_scheme;

/// Explicit Euler, eqs. 17-19 (src/scheme_explicit.c).
extern const drape_scheme drape_scheme_euler;
/// Verlet, eq. 20 (src/scheme_explicit.c).
extern const drape_scheme drape_scheme_verlet;
/// Semi-implicit: the stiffness's positive part implicit, solved by CG (src/semi_implicit.c).
extern const drape_scheme drape_scheme_semi_implicit;
/// Implicit: backward Euler by Newton on the incremental potential (src/implicit.c).
extern const drape_scheme drape_scheme_implicit;

/// The scheme of a DRAPE_INTEGRATOR_* value, or NULL for any other value.
const drape_scheme* drape_scheme_of(int32_t integrator);

/// A bound of every scheme's bytes, fixed + per_node * m n: the largest parts of any scheme's bound.
void drape_scheme_bytes_bound(size_t* fixed, size_t* per_node);

/// 1 if the surface's scheme has all of the traits.
static inline int surface_scheme_has(const surface* s, uint32_t traits)
{
    return (s->scheme->traits & traits) == traits;
}

#endif
