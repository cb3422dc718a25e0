/* NRRD with detached data (.nhdr + data file, teem): the input is split at
 * its first NUL byte into the header, written as in.nhdr, and the data,
 * written as d.raw next to it (the seeds' headers say "data file: d.raw";
 * gzip'ed data is just bytes in d.raw with "encoding: gzip").  Without a
 * NUL the whole input is the header and there is no d.raw. */
#include <string.h>
#include <unistd.h>
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *nul = memchr(data, '\0', size);
    size_t hl = nul ? (size_t)(nul - data) : size;
    const char *hdr = fuzz_path(0, "in.nhdr"), *dat = fuzz_path(1, "d.raw");
    if (fuzz_names_special_file(data, hl))
        return 0;
    fuzz_write(hdr, data, hl);
    if (nul)
        fuzz_write(dat, nul + 1, size - hl - 1);
    else
        unlink(dat);
    fuzz_load(hdr, NULL, 0, 0);
    return 0;
}
