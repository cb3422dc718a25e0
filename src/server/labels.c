/* src/server: the label table beside a volume of the data directory, for
 * the open reply (docs/protocol.md "volume") and the labels classifier. */
#define _DEFAULT_SOURCE   /* realpath */
#include <stdlib.h>
#include <string.h>
#include "server/internal.h"

/* The label table beside a volume of the data directory (sc_labels_beside:
 * mricron's aal.nii.gz and aal.nii.lut/.txt), when its real path lies in
 * the volume's own folder: handed to the labels classifier as text (the
 * pipeline reads no files named by parameters) and returned as
 * [{"value", "name", "rgb": [R, G, B] 0..255}] for the browser's hover
 * readout; JSON null when there is none or it cannot be read. */
json_t *sc_srv_open_labels(sc_pipeline *pipe, const char *path)
{
    char beside[4096], *real = NULL, *dir = NULL, *text = NULL;
    sc_labels *t = NULL;
    json_t *out = json_null();
    if (!sc_labels_beside(path, beside, sizeof beside))
        return out;
    real = realpath(beside, NULL);
    dir = realpath(path, NULL);
    char *slash = dir ? strrchr(dir, '/') : NULL;
    if (!real || !slash || strncmp(real, dir, (size_t)(slash - dir + 1)) ||
        strchr(real + (slash - dir + 1), '/') || sc_labels_load(NULL, real, &t) ||
        sc_labels_format(NULL, t, &text) ||
        sc_pipeline_set(NULL, pipe, "labels.table", text) ||
        sc_pipeline_commit(NULL, pipe))
        goto done;
    json_decref(out);
    out = json_array();
    for (int i = 0; i < t->count; i++) {
        const sc_label *l = &t->label[i];
        json_array_append_new(out, json_pack("{s:I, s:s, s:[i,i,i]}", "value",
                                             (json_int_t)l->value, "name", l->name, "rgb",
                                             (int)(l->rgb[0] * 255.0f + 0.5f),
                                             (int)(l->rgb[1] * 255.0f + 0.5f),
                                             (int)(l->rgb[2] * 255.0f + 0.5f)));
    }
done:
    free(text);
    free(real);
    free(dir);
    sc_labels_destroy(&t);
    return out;
}

