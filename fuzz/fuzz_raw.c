/* Raw voxels with a --raw spec: the input's first line is
 * "SPEC[ OFFSET]" (e.g. "64x64x32:uint16:be 16"), the rest is the file.
 * The spec parser and the size checks (dims, offset, file size) are what
 * is fuzzed. */
#include <stdlib.h>
#include <string.h>
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *nl = memchr(data, '\n', size);
    size_t hl = nl ? (size_t)(nl - data) : size;
    char *spec = fuzz_strndup(data, hl), *sp;
    long long offset = 0;
    const char *path = fuzz_path(0, "in.raw");
    if ((sp = strchr(spec, ' '))) {
        *sp = '\0';
        offset = strtoll(sp + 1, NULL, 10);   /* negative ones too */
    }
    fuzz_write(path, nl ? nl + 1 : data + size, nl ? size - hl - 1 : 0);
    fuzz_load(path, spec, offset, 0);
    free(spec);
    return 0;
}
