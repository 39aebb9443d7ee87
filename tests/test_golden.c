/* Golden digests of the float build: the seven sample scenes after a fixed number of iterations,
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
    {"photo40", 200, UINT64_C(0x9bf7aff6434d18f6), UINT64_C(0x1ef17332b97104c8)},
    {"armchair", 100, UINT64_C(0xdf7c185789913dff), UINT64_C(0x93681e2a42dd7f26)},
    {"crumpled", 40, UINT64_C(0xb3cdbf6477c0a60f), UINT64_C(0x63a56c7bbfd8ebce)},
    {"curtain", 10, UINT64_C(0x566a0cf4214d14f9), UINT64_C(0xa0c9b737650024d5)},
};

int main(void)
{
    static golden_suite suite = {golden_recorded, "float", {{NULL, 0, 0, 0}}};
    return golden_run_suite("golden", &suite);
}
