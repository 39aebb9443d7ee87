/* drape_cpu_has_avx2: run-time CPU feature detection for the kernels' copies (src/vectorize.h).
 * cpuid and xgetbv are read directly (cpuid.h is inline assembly), so the core still links
 * against nothing, and nothing is cached in global state. */
#include "drape/drape.h"

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#include <cpuid.h>
#include <stdint.h>

/* XCR0: bits 1 and 2 say the operating system saves the xmm and ymm registers. */
static uint64_t extended_control_register0(void)
{
    uint32_t low, high;
    __asm__ __volatile__("xgetbv" : "=a"(low), "=d"(high) : "c"(0));
    return ((uint64_t)high << 32) | low;
}

int32_t drape_cpu_has_avx2(void)
{
    unsigned int eax, ebx, ecx, edx;
    if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return 0;
    const unsigned int osxsave = 1u << 27, avx = 1u << 28;
    if ((ecx & osxsave) == 0 || (ecx & avx) == 0) return 0;
    if ((extended_control_register0() & 6u) != 6u) return 0;
    if (__get_cpuid_max(0, 0) < 7) return 0;
    __cpuid_count(7, 0, eax, ebx, ecx, edx);
    return (ebx & (1u << 5)) != 0; /* leaf 7, ebx bit 5: AVX2 */
}
#else
int32_t drape_cpu_has_avx2(void) { return 0; }
#endif
