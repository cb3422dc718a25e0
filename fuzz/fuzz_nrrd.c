/* NRRD with attached data (.nrrd, teem): the input is the file (header,
 * blank line, data in any encoding: raw, ascii, hex, gzip, bzip2).  A
 * "data file:" line makes it detached: the file it names is read relative
 * to the scratch directory (fuzz_nhdr.c gives it one). */
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_path(0, "in.nrrd");
    if (fuzz_names_special_file(data, size))
        return 0;
    fuzz_write(path, data, size);
    fuzz_load(path, NULL, 0, 0);
    return 0;
}
