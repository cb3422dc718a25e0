/* Child processes: the anchors, the python checks and bench/plot.py, run
 * with their stdout captured and their stderr in a log. */
#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#include "suite.h"

extern char **environ;

/* Reads fd to its end into a NUL-terminated malloc'ed string (NULL when
 * out of memory, the output then drained and dropped). */
static char *read_all(int fd)
{
    size_t cap = 4096, len = 0;
    char *out = malloc(cap);
    for (;;) {
        if (out && len + 1024 > cap) {
            char *n = realloc(out, cap * 2);
            if (!n) {
                free(out);
                out = NULL;
            } else {
                out = n;
                cap *= 2;
            }
        }
        char sink[1024];
        char *dst = out ? out + len : sink;
        ssize_t r = read(fd, dst, 1023);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            break;
        if (out)
            len += (size_t)r;
    }
    if (out)
        out[len] = 0;
    return out;
}

int run_child(char *const argv[], const char *errlog, child *c)
{
    int fd[2];
    posix_spawn_file_actions_t fa;
    pid_t pid;
    uint64_t t0 = sc_now_ns();

    c->status = -1;
    c->out = NULL;
    c->wall_ms = 0;
    if (pipe(fd))
        return -1;
    if (posix_spawn_file_actions_init(&fa)) {
        close(fd[0]);
        close(fd[1]);
        return -1;
    }
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_addopen(&fa, 2, errlog ? errlog : "/dev/null",
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    posix_spawn_file_actions_addclose(&fa, fd[1]);
    int rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    if (rc) {
        close(fd[0]);
        errno = rc;
        return -1;
    }
    c->out = read_all(fd[0]);
    close(fd[0]);
    int ws;
    while (waitpid(pid, &ws, 0) < 0)
        if (errno != EINTR)
            return -1;
    c->status = WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + WTERMSIG(ws);
    c->wall_ms = (double)(sc_now_ns() - t0) * 1e-6;
    return 0;
}

json_t *last_json_line(const char *text)
{
    json_t *found = NULL;
    if (!text)
        return NULL;
    for (const char *s = text; *s;) {
        size_t n = strcspn(s, "\n");
        if (*s == '{') {
            json_t *o = json_loadb(s, n, 0, NULL);
            if (o && json_is_object(o)) {
                json_decref(found);
                found = o;
            } else
                json_decref(o);
        }
        s += n;
        if (*s == '\n')
            s++;
    }
    return found;
}

char *join_argv(char *const argv[])
{
    size_t n = 1;
    for (int i = 0; argv[i]; i++)
        n += strlen(argv[i]) + 3;
    char *s = malloc(n), *p = s;
    if (!s)
        return NULL;
    for (int i = 0; argv[i]; i++) {
        int q = strchr(argv[i], ' ') != NULL;
        p += sprintf(p, "%s%s%s%s", i ? " " : "", q ? "'" : "", argv[i], q ? "'" : "");
    }
    return s;
}

int python_has(const bench *b, const char *module)
{
    char code[64];
    child c;
    snprintf(code, sizeof code, "import %s", module);
    char *argv[] = {"timeout", "120", (char *)b->python, "-c", code, NULL};
    if (access(b->python, X_OK) || run_child(argv, NULL, &c))
        return 0;
    free(c.out);
    return c.status == 0;
}

/* The plot script's stdout: one file name a line. */
static json_t *lines_of(const char *text)
{
    json_t *files = json_array();
    for (const char *s = text; s && *s;) {
        size_t n = strcspn(s, "\n");
        if (n)
            json_array_append_new(files, json_stringn(s, n));
        s += n;
        if (*s)
            s++;
    }
    return files;
}

void run_plot(bench *b, const char *json_path)
{
    json_t *pl = json_object();
    char log[PATH_MAX + 32];
    snprintf(log, sizeof log, "%s/plot.log", b->outdir);
    if (!b->plot) {
        json_object_set_new(pl, "status", json_string("skipped: --no-plot"));
    } else if (access(b->python, X_OK) || access(b->plot_py, R_OK)) {
        say(b, "\nplots: skipped (%s or %s missing)\n", b->python, b->plot_py);
        json_object_set_new(pl, "status", json_string("skipped: python3 or plot.py missing"));
    } else {
        child c;
        char *argv[] = {"timeout", "300", b->python, b->plot_py, (char *)json_path,
                        (char *)b->outdir, NULL};
        remove(log);
        if (run_child(argv, log, &c)) {
            say(b, "\nplots: cannot run %s: %s\n", b->python, strerror(errno));
            json_object_set_new(pl, "status", json_string("failed"));
        } else if (c.status == 3) {
            say(b, "\nplots: skipped: %s has no matplotlib (scripts/setup-bench installs "
                   "python3-matplotlib)\n", b->python);
            json_object_set_new(pl, "status", json_string("skipped: no matplotlib"));
        } else if (c.status) {
            say(b, "\nplots: bench/plot.py failed (exit %d, see %s)\n", c.status, log);
            json_object_set_new(pl, "status", json_string("failed"));
        } else {
            json_t *files = lines_of(c.out);
            json_object_set_new(pl, "status", json_string("ok"));
            say(b, "plots:    ");
            for (size_t i = 0; i < json_array_size(files); i++)
                say(b, " %s", json_string_value(json_array_get(files, i)));
            say(b, "%s\n", json_array_size(files) ? "" : " none (no sweep or thread data)");
            json_object_set_new(pl, "files", files);
        }
        free(c.out);
    }
    json_object_set_new(b->root, "plots", pl);
}
