/* Golden digests of the float build: the seven sample scenes and the fixture rows of the other integrators after a fixed number of iterations,
 * their final positions and velocities hashed byte for byte (tests/golden.h says how) and
 * compared with the digests recorded below, at 1, 2 and 4 threads and with both kernel copies.
 *
 * A change of the arithmetic must update these on purpose, in its own commit, with the reason.
 * To get the new table: DRAPE_GOLDEN_PRINT=1 build/tests/test_golden (it prints the digests it
 * found in this syntax), paste it here, and say in the commit why the bytes changed. */
#include "golden.h"

/* Recorded on x86-64 (gcc 12, -O2, the Makefile's flags); i386 with SSE2 and aarch64 give the same. */
static const golden_digest golden_recorded[GOLDEN_SCENE_COUNT] = {
    {"flag8", 2000, UINT64_C(0x15df68c464da9916), UINT64_C(0x43da1b14dd757f9f)},
    {"flag", 500, UINT64_C(0xf1c924fda808ec3f), UINT64_C(0x61189cc91e786900)},
    {"flag_wind", 300, UINT64_C(0x4e5a3e169c70d523), UINT64_C(0x8bf94209a0c33f46)},
    {"photo40", 200, UINT64_C(0xc72caf4fcb24ed54), UINT64_C(0x27588f0a164888cc)},
    {"armchair", 100, UINT64_C(0x0fdc523ce00ce3a3), UINT64_C(0x7434768941e4e109)},
    {"crumpled", 40, UINT64_C(0xf5500f5fbf985080), UINT64_C(0xb25f84e8290a4308)},
    {"curtain", 10, UINT64_C(0x9f8e241408d490ed), UINT64_C(0xfb3d5a41a82ab3bc)},
    {"golden/euler_effects", 150, UINT64_C(0xce7b5b839154bbd8), UINT64_C(0xe5be4fbbaad06005)},
    {"golden/verlet", 150, UINT64_C(0x900255019eb13b11), UINT64_C(0x8912fc6f26f919a4)},
    {"golden/semi_implicit", 72, UINT64_C(0xe90009bf5a0aa66e), UINT64_C(0x277a7afbc80a320b)},
    {"golden/implicit", 36, UINT64_C(0xf95c6f799edce79b), UINT64_C(0x1c7e3aa2cded023f)},
    {"golden/implicit_game", 36, UINT64_C(0x7ba6ef7be2a03c99), UINT64_C(0x3778e4bfd18b289d)},
    {"golden/implicit_self", 36, UINT64_C(0x59c0b04beaa44326), UINT64_C(0x4c3eae1311571661)},
};

int main(void)
{
    static golden_suite suite = {golden_recorded, "float", {{NULL, 0, 0, 0}}};
    return golden_run_suite("golden", &suite);
}
