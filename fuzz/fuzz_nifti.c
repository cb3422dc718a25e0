/* NIfTI-1/-2 (.nii): the input is the file.  Volume 0 and, for a 4-D
 * file, volume 1 (the reader's offset arithmetic). */
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_path(0, "in.nii");
    fuzz_write(path, data, size);
    if (fuzz_load(path, NULL, 0, 0) == 0)
        fuzz_load(path, NULL, 0, 1);
    return 0;
}
