/* The data directory as a jail: names are relative, have no "..", and
 * resolve (symbolic links followed) to a regular file inside the
 * directory, or to a folder of DICOM files there (a series); the listing
 * shows only such files and folders. */
#define _DEFAULT_SOURCE
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include "io/io_internal.h"
#include "server/internal.h"
#include "core/alloc.h"

#define LIST_MAX_ENTRIES 10000
#define LIST_MAX_DEPTH 8

int sc_jail_resolve(sc_context *ctx, const char *root, const char *name,
                    char *out, size_t size)
{
    char joined[PATH_MAX + SC_NAME_MAX + 2], real[PATH_MAX];
    struct stat st;
    const char *c;

    if (!root[0])
        return sc_error(ctx, SC_EIO, "'%s': this server has no data "
                        "directory (start it with --data DIR)", name);
    if (!name[0] || strlen(name) > SC_NAME_MAX)
        return sc_error(ctx, SC_EINVAL, "volume name: expected 1..%d "
                        "characters", SC_NAME_MAX);
    if (name[0] == '/' || strchr(name, '\\'))
        return sc_error(ctx, SC_EFORBIDDEN, "'%s': names are relative to the "
                        "data directory, with '/'", name);
    for (c = name; *c; ) {
        const char *e = strchr(c, '/');
        size_t n = e ? (size_t)(e - c) : strlen(c);
        if (n == 0 || (n == 1 && c[0] == '.') ||
            (n == 2 && c[0] == '.' && c[1] == '.'))
            return sc_error(ctx, SC_EFORBIDDEN, "'%s': empty, '.' or '..' path "
                            "components are not allowed", name);
        c += n + (e ? 1 : 0);
        if (!e)
            break;
    }
    snprintf(joined, sizeof joined, "%s/%s", root, name);
    if (!realpath(joined, real)) {
        if (errno == ENOENT || errno == ENOTDIR)
            return sc_error(ctx, SC_EIO, "'%s': no such volume in the data "
                            "directory", name);
        return sc_error(ctx, SC_EIO, "'%s': %s", name, strerror(errno));
    }
    if (!sc_path_inside(root, real))
        return sc_error(ctx, SC_EFORBIDDEN, "'%s': leads out of the data "
                        "directory", name);
    uint64_t bytes;
    if (stat(real, &st) != 0 ||
        !(S_ISREG(st.st_mode) || (S_ISDIR(st.st_mode) && sc_dicom_folder(real, &bytes))))
        return sc_error(ctx, SC_EIO, "'%s': not a regular file or a folder of DICOM "
                        "files", name);
    if (strlen(real) >= size)
        return sc_error(ctx, SC_ELIMIT, "'%s': path too long", name);
    strcpy(out, real);
    return SC_OK;
}

typedef struct lister {
    const char *root;
    json_t *list;
    int count;
} lister;

static void walk(lister *l, const char *rel, int depth)
{
    char dir[PATH_MAX];
    DIR *d;
    struct dirent *e;
    snprintf(dir, sizeof dir, "%s%s%s", l->root, rel[0] ? "/" : "", rel);
    if (depth > LIST_MAX_DEPTH || !(d = opendir(dir)))
        return;
    while ((e = readdir(d)) && l->count < LIST_MAX_ENTRIES) {
        char r[PATH_MAX], full[PATH_MAX + 2], real[PATH_MAX];
        struct stat st;
        if (e->d_name[0] == '.')
            continue;   /* also hides dot files */
        if (snprintf(r, sizeof r, "%s%s%s", rel, rel[0] ? "/" : "",
                     e->d_name) >= (int)sizeof r)
            continue;
        snprintf(full, sizeof full, "%s/%s", l->root, r);
        if (!realpath(full, real) || !sc_path_inside(l->root, real) ||
            stat(real, &st) != 0)
            continue;
        uint64_t bytes;
        if (S_ISDIR(st.st_mode)) {
            json_t *o;
            if (sc_dicom_folder(real, &bytes) && strlen(r) <= SC_NAME_MAX &&
                (o = json_pack("{s:s, s:I}", "name", r, "bytes", (json_int_t)bytes))) {
                json_array_append_new(l->list, o);   /* a DICOM series */
                l->count++;
            }
            walk(l, r, depth + 1);
        } else if (S_ISREG(st.st_mode) && sc_volume_ext_match(r, 0) &&
                   strlen(r) <= SC_NAME_MAX) {
            json_t *o = json_pack("{s:s, s:I}", "name", r, "bytes",
                                  (json_int_t)st.st_size);
            if (o) {
                json_array_append_new(l->list, o);
                l->count++;
            }
        }
    }
    closedir(d);
}

static int by_name(const void *a, const void *b)
{
    json_t *x = *(json_t *const *)a, *y = *(json_t *const *)b;
    return strcmp(json_string_value(json_object_get(x, "name")),
                  json_string_value(json_object_get(y, "name")));
}

json_t *sc_jail_list(const char *root)
{
    lister l = {root, json_array(), 0};
    json_t **v, *sorted;
    size_t n;
    if (!l.list || !root[0])
        return l.list;
    walk(&l, "", 0);
    n = json_array_size(l.list);
    v = sc_malloc((n ? n : 1) * sizeof *v);
    sorted = json_array();
    if (!v || !sorted) {
        free(v);
        json_decref(sorted);
        return l.list;
    }
    for (size_t i = 0; i < n; i++)
        v[i] = json_array_get(l.list, i);
    qsort(v, n, sizeof *v, by_name);
    for (size_t i = 0; i < n; i++)
        json_array_append(sorted, v[i]);
    free(v);
    json_decref(l.list);
    return sorted;
}
