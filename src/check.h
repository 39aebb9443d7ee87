/* Checks: DRAPE_ASSERT for internal invariants, and the cookie of defs.
 * DRAPE_ASSERT: internal invariants (pool blocks, constraint lists, band ranges, handle slots).
 * On unless NDEBUG is defined: the library's default build, the tests and the sanitizer build keep
 * them; a release build may define NDEBUG. A failed check traps at once (no stdio, no abort(), so
 * the core stays free of the C library): a broken invariant means memory is already corrupt, and
 * going on would spread it. Only on paths that run once per call or per band, never per node. */
#ifndef DRAPE_CHECK_H
#define DRAPE_CHECK_H

#if defined(NDEBUG)
#define DRAPE_ASSERT(condition) ((void)0)
#elif defined(__GNUC__) || defined(__clang__)
#define DRAPE_ASSERT(condition) ((condition) ? (void)0 : __builtin_trap())
#elif defined(_MSC_VER)
#define DRAPE_ASSERT(condition) ((condition) ? (void)0 : __debugbreak())
#else
/* A compiler with no trap intrinsic: the checks compile to their condition only. */
#define DRAPE_ASSERT(condition) ((void)(condition))
#endif

/// Marks defs made by the drape_default_* functions (their internal_value); every call that takes a
/// def checks it, so that a zeroed or stack-garbage struct is refused instead of read.
#define DEF_COOKIE 0x64656631u

#endif
