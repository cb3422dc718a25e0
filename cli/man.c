/* shearcast man: the manual page, shearcast(1), in roff.
 *
 * Nothing in it is written twice: for every command it runs the command's
 * own --help (the text sc_option_help generates from the option tables,
 * with the command's head and tail) in this process, captures it, and
 * turns its layout into man macros: "usage:" lines into the synopsis of
 * the command, option entries ("  -o, --output FILE     help", the help
 * in column 24 and its further lines indented to it) into .TP items, a
 * group title ("volume options:") into .SS, and every other line verbatim
 * (no-fill).  The build writes build/shearcast.1 with it and
 * `cmake --install` puts that under share/man/man1. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "cli.h"

#define HELP_COLUMN 24   /* src/core/option.c */

/* Text for roff: backslashes, minus signs (options stay copyable), and a
 * leading '.' or '\'' that would read as a request. */
static void roff(FILE *out, const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (i == 0 && (s[0] == '.' || s[0] == '\''))
            fputs("\\&", out);
        if (s[i] == '\\')
            fputs("\\e", out);
        else if (s[i] == '-')
            fputs("\\-", out);
        else
            fputc(s[i], out);
    }
}

static void roff_line(FILE *out, const char *s)
{
    roff(out, s, strlen(s));
    fputc('\n', out);
}

static int is_entry(const char *l)
{
    return l[0] == ' ' && l[1] == ' ' && l[2] == '-';
}

static int is_continuation(const char *l)
{
    size_t i = 0;
    while (l[i] == ' ')
        i++;
    return i == HELP_COLUMN && l[i];
}

static int is_title(const char *l)
{
    size_t n = strlen(l);
    return n > 1 && l[0] != ' ' && l[n - 1] == ':' && strncmp(l, "usage:", 6);
}

/* One command's help text as man macros. */
static void convert(FILE *out, char *text)
{
    int nofill = 0, entry = 0;
    for (char *l = strtok(text, "\n"); l; l = strtok(NULL, "\n")) {
        if (entry && is_continuation(l)) {
            roff_line(out, l + HELP_COLUMN);
            continue;
        }
        entry = 0;
        if (is_entry(l) || is_title(l) || !strncmp(l, "usage: ", 7)) {
            if (nofill)
                fputs(".fi\n", out);
            nofill = 0;
        }
        if (!strncmp(l, "usage: ", 7)) {
            fputs(".PP\n.B ", out);
            roff_line(out, l + 7);
        } else if (is_title(l)) {
            fputs(".SS ", out);
            roff(out, l, strlen(l) - 1);
            fputc('\n', out);
        } else if (is_entry(l)) {
            const char *h = strlen(l) > HELP_COLUMN ? l + HELP_COLUMN : "";
            size_t n = (size_t)(h - l);
            if (*h && h[-1] != ' ') {   /* a head too long for its column */
                const char *gap = strstr(l + 2, "  ");
                h = gap ? gap + strspn(gap, " ") : "";
                n = gap ? (size_t)(gap - l) : strlen(l);
            }
            while (n > 2 && l[n - 1] == ' ')
                n--;
            fputs(".TP\n.B ", out);
            roff(out, l + 2, n - 2);
            fputc('\n', out);
            if (*h)
                roff_line(out, h);
            entry = 1;
        } else {
            if (!nofill)
                fputs(".PP\n.nf\n", out);
            nofill = 1;
            roff_line(out, l);
        }
    }
    if (nofill)
        fputs(".fi\n", out);
}

/* Runs "shearcast NAME --help" here with stdout into a temporary file;
 * the text, malloc'ed, or NULL. */
static char *help_of(const cli_command *c)
{
    char name[32], flag[] = "--help", *argv[] = {name, flag, NULL}, *text = NULL;
    FILE *tmp = tmpfile();
    int saved, rc;
    long len;
    snprintf(name, sizeof name, "%s", c->name);
    if (!tmp)
        return NULL;
    fflush(stdout);
    saved = dup(STDOUT_FILENO);
    if (saved < 0 || dup2(fileno(tmp), STDOUT_FILENO) < 0) {
        fclose(tmp);
        return NULL;
    }
    rc = c->run(2, argv);
    fflush(stdout);
    dup2(saved, STDOUT_FILENO);
    close(saved);
    if (rc == CLI_OK && (len = ftell(tmp)) >= 0 && (text = malloc((size_t)len + 1))) {
        rewind(tmp);
        text[fread(text, 1, (size_t)len, tmp)] = '\0';
    }
    fclose(tmp);
    return text;
}

int cli_man(int argc, char **argv)
{
    const cli_command *c;
    if (argc > 1)
        return cli_usage_error("man: no options or arguments (shearcast man > shearcast.1)");
    printf(".TH SHEARCAST 1 \"\" \"shearcast %s\" \"User Commands\"\n"
           ".SH NAME\nshearcast \\- shear\\-warp volume rendering: images, a render "
           "server, benchmarks\n"
           ".SH SYNOPSIS\n.B shearcast\n.I COMMAND\n[\\fIoptions\\fR]\n.br\n"
           ".B shearcast\n.I COMMAND\n.B \\-\\-help\n"
           ".SH DESCRIPTION\nshearcast renders volumes (NIfTI, NRRD, VolPack, raw) "
           "with the shear\\-warp factorization, on threads, SIMD and MPI ranks. "
           "Each command below is documented by its own \\fB\\-\\-help\\fR, "
           "which this page collects.\n.SH COMMANDS\n", SC_VERSION);
    for (c = cli_commands; c->name; c++) {
        if (c->run == cli_man)
            continue;
        fputs(".TP\n.B ", stdout);
        roff_line(stdout, c->name);
        roff_line(stdout, c->help);
    }
    for (c = cli_commands; c->name; c++) {
        char *text;
        if (c->run == cli_man)
            continue;
        if (!(text = help_of(c)))
            return cli_usage_error("man: shearcast %s --help failed", c->name);
        fputs(".SH \"SHEARCAST ", stdout);
        for (const char *s = c->name; *s; s++)
            putchar(*s >= 'a' && *s <= 'z' ? *s - 'a' + 'A' : *s);
        fputs("\"\n", stdout);
        convert(stdout, text);
        free(text);
    }
    printf(".SH EXIT STATUS\n0 success, 1 an internal error, 2 bad input or usage "
           "(a one\\-line message on standard error names the file or option).\n"
           ".SH SEE ALSO\nThe documentation in the source tree's docs/, and "
           "\\fBshearcast handlers \\-\\-markdown\\fR for the handlers and their "
           "parameters.\n");
    return ferror(stdout) ? CLI_FAIL : CLI_OK;
}
