/* VolPack .den: the input is the file. */
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_path(0, "in.den");
    fuzz_write(path, data, size);
    fuzz_load(path, NULL, 0, 0);
    return 0;
}
