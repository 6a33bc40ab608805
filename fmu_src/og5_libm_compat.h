/* The libm entry points of the x86_64 glibc baseline for the FMUs' Linux binaries.
 *
 * glibc 2.29 gave exp, exp2, log, log2 and pow new symbol versions (GLIBC_2.29, without the
 * old SVID error handling). A library linked on a newer system references those and does
 * not load where glibc is older (RHEL/Rocky 8: 2.28, Ubuntu 18.04: 2.27). Compiled with
 * -DOG5_LIBM_COMPAT on x86_64 Linux with glibc (as og5_fmi builds the FMUs' binaries), this
 * header binds the references to the versions every glibc has had since 2.2.5 (what the
 * manylinux2014 baseline, glibc 2.17, provides); such a library must then be linked with
 * -lm. They compute the same values: on glibc 2.36 both entry points of each function
 * agreed bit for bit on 2e7 inputs (finite, subnormal, huge, inf, nan). Without the macro
 * (an importer building the sources for its own system), and on other platforms (mingw,
 * macOS, musl, other CPUs), it only includes <math.h>. Included by og5_names.h.
 */
#ifndef OG5_LIBM_COMPAT_H
#define OG5_LIBM_COMPAT_H
#include <math.h>

#if defined(__x86_64__) && defined(__linux__) && defined(__GLIBC__) && \
    defined(OG5_LIBM_COMPAT)
__asm__(".symver exp,exp@GLIBC_2.2.5");
__asm__(".symver exp2,exp2@GLIBC_2.2.5");
__asm__(".symver log,log@GLIBC_2.2.5");
__asm__(".symver log2,log2@GLIBC_2.2.5");
__asm__(".symver pow,pow@GLIBC_2.2.5");
#endif

#endif
