/*
 * libFuzzer entry (clang -fsanitize=fuzzer): the same targets and contracts
 * as fuzz_main.c, the values taken from the fuzzer's bytes (fz_init_bytes),
 * so coverage guidance steers them.  The first byte picks the target (and, for the generic
 * planar path, the robot's row).
 */
#include <stddef.h>
#include <stdint.h>

#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fz_t f;
    if (size < 1) {
        return 0;
    }
    fz_init_bytes(&f, data + 1, size - 1);
    switch (data[0] % 9u) {
    case 0: fz_wip_kernels(&f); break;
    case 1: fz_wip_double_motor(&f); break;
    case 2: fz_biped_kernels(&f); break;
    case 3: fz_wip_controller(&f, 64); break;
    case 4: fz_biped_loop(&f, 64); break;
    case 5: fz_planar(&f, (int)((unsigned)(data[0] / 9u) % (unsigned)fz_planar_count())); break;   /* the row */
    case 6: fz_wip_sim(&f, 1); break;
    case 7: fz_cli(&f); break;
    default: fz_wip_kernels(&f); fz_biped_kernels(&f); break;
    }
    return 0;
}
