/* NIfTI-1/-2 compressed (.nii.gz, niftilib's znz on zlib).  An input that
 * starts with the gzip magic (1f 8b) is the file as it is (corrupt and
 * truncated streams, several members); any other input is the
 * uncompressed file, gzip'ed here, so mutations act on the header and the
 * voxels behind the compression. */
#include <stdlib.h>
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_path(0, "in.nii.gz");
    if (size >= 2 && data[0] == 0x1f && data[1] == 0x8b) {
        fuzz_write(path, data, size);
    } else {
        size_t n;
        unsigned char *gz = fuzz_gzip(data, size, &n);
        fuzz_write(path, gz, n);
        free(gz);
    }
    if (fuzz_load(path, NULL, 0, 0) == 0)
        fuzz_load(path, NULL, 0, 1);
    return 0;
}
