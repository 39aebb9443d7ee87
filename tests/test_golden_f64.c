/* Golden digests of the double build (DRAPE_DOUBLE, libdrape_f64.a): the seven sample scenes and the fixture rows of the other integrators
 * after a fixed number of iterations, their final positions and velocities hashed byte for byte
 * (tests/golden.h says how) and compared with the digests recorded below, at 1, 2 and 4 threads
 * and with both kernel copies.
 *
 * A change of the arithmetic must update these on purpose, in its own commit, with the reason.
 * To get the new table: DRAPE_GOLDEN_PRINT=1 build/tests/test_golden_f64 (it prints the digests it
 * found in this syntax), paste it here, and say in the commit why the bytes changed. */

/* The sample pool compiled into this suite, for the double build: the Makefile links the double
 * suites without libdrape_samples.a, whose drape_task_pool_attach fills the float layout of
 * drape_world_def (its drape_real fields are floats there). */
#include "task_pool.c"

#include "golden.h"

/* Recorded on x86-64 (gcc 12, -O2, the Makefile's flags); i386 with SSE2 and aarch64 give the same. */
static const golden_digest golden_recorded[GOLDEN_SCENE_COUNT] = {
    {"flag8", 2000, UINT64_C(0xb0dbaf0de4b311cd), UINT64_C(0x8a89967d1e19ab70)},
    {"flag", 500, UINT64_C(0x9557048d21561120), UINT64_C(0x8633b5feec1718a1)},
    {"flag_wind", 300, UINT64_C(0x9fd5309fa2b9ce1e), UINT64_C(0x5f8f496fbc4ece90)},
    {"photo40", 200, UINT64_C(0x41a1cef3866c85f4), UINT64_C(0x9c829c2c6f200c97)},
    {"armchair", 100, UINT64_C(0x8e51e7153ea36d1c), UINT64_C(0xdf3fe428ac0f03bd)},
    {"crumpled", 40, UINT64_C(0xc3e88cadb0e166c3), UINT64_C(0x1b105cc6aac48931)},
    {"curtain", 10, UINT64_C(0x03d5ae35ca21a64a), UINT64_C(0x996b36857e0e1172)},
    {"golden/euler_effects", 150, UINT64_C(0x8b807ced22a6d811), UINT64_C(0xb798ca5372f55e56)},
    {"golden/verlet", 150, UINT64_C(0x134c48bb6162e08c), UINT64_C(0xfc5601e8b99fca80)},
    {"golden/semi_implicit", 72, UINT64_C(0xc2223a936a3cd535), UINT64_C(0x8df3e406025d1a6b)},
    {"golden/implicit", 36, UINT64_C(0xd54b3ca0f02f4ecc), UINT64_C(0xd540de570ec06616)},
    {"golden/implicit_game", 36, UINT64_C(0x938b5f2b75f9da8f), UINT64_C(0xb88dab48bfe8bf32)},
    {"golden/implicit_self", 36, UINT64_C(0x3f89a7f3ce0259b4), UINT64_C(0x3ab4e706d9c49eac)},
};

int main(void)
{
    static golden_suite suite = {golden_recorded, "double", {{NULL, 0, 0, 0}}};
    return golden_run_suite("golden_f64", &suite);
}
