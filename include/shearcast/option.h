/* shearcast — command-line options described by tables.
 *
 * A program (the shearcast subcommands, the bench program) declares its
 * options as NULL-name-terminated const tables of sc_option, each an
 * sc_param (name, help, type, offset into a target struct, default, range,
 * choices) plus what the command line needs: a metavar, a short name and,
 * for compound values (WxH, AZ,EL,ROLL, X,Y, byte sizes, repeatable
 * lists), a value parser.  Parsing, range checks, defaults and the help
 * text are generic walks over the tables:
 *
 *   static const sc_option opts[] = {
 *       {{"size", "image size (default 512x512)", .offset = offsetof(args, wh),
 *         .def.s = "512x512", .min = 1, .max = SC_MAX_IMAGE},
 *        .metavar = "WxH", .parse = sc_option_wxh},
 *       {{"threads", "worker threads", SC_PARAM_INT, offsetof(args, threads),
 *         {.i = 0}, 1, 1024}, .metavar = "N"},
 *       {{NULL}}};
 *   const sc_option_group groups[] = {{NULL, opts, &a}, {NULL}};
 *   sc_option_defaults(&ctx, groups);
 *   sc_option_parse(&ctx, "render", argc, argv, groups, operand, &a, &help);
 *
 * Both "--name VALUE" and "--name=VALUE" are accepted, "-x VALUE" for a
 * short name, "--" ends the options, and an argument starting with '-'
 * that no table knows is "unknown option" wherever it stands.
 */
#ifndef SHEARCAST_OPTION_H
#define SHEARCAST_OPTION_H

#include "param.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sc_option sc_option;

/* A value parser for compound values: parses text for option o and stores
 * it at field (the target plus o->p.offset).  label names the option in
 * messages ("--size").  Returns SC_OK or the error it recorded in ctx. */
typedef int (*sc_option_parser)(sc_context *ctx, const sc_option *o,
                                const char *label, const char *text,
                                void *field);

enum {
    /* The value may be left out ("--timings", "--timings json"): then the
     * option takes `implicit`; the next argument is taken as its value
     * only if it is one of p.items (ENUM). */
    SC_OPTION_OPTIONAL = 1u << 0
};

struct sc_option {
    /* p.name: the long name without "--" ([a-z0-9-]); NULL ends the table.
     * p.help: the help text; '\n' starts another line of it.
     * p.type, p.offset, p.def, p.min, p.max, p.items: as for handler
     * parameters (BOOL, INT, ENUM: int; FLOAT: double), checked by
     * sc_param_parse_as, except that STRING stores the argument's own
     * text (const char *: borrowed, it lives as long as argv) and that
     * with a parser p.type is unused and p.def.s, if set, is parsed as
     * the default.  p.flags: SC_PARAM_ADVANCED leaves it out of the help. */
    sc_param p;
    const char *metavar;     /* "WxH" in the help; NULL: a flag (BOOL, no
                                value; "--flag=false" is accepted) */
    char short_name;         /* 'o' for "-o", or 0 */
    unsigned flags;          /* SC_OPTION_* */
    sc_option_parser parse;  /* NULL: by p.type */
    const char *implicit;    /* SC_OPTION_OPTIONAL: the value when left out */
};

/* The tables of one command: each fills its own target struct. */
typedef struct sc_option_group {
    const char *title;       /* heading of its part of the help ("volume
                                options:"), NULL: none */
    const sc_option *table;  /* NULL ends the list of groups */
    void *target;            /* the offsets of table are into this */
} sc_option_group;

/* Called for each operand (an argument that is not an option: one not
 * starting with '-', "-" itself, and everything after "--"), in order. */
typedef int (*sc_option_operand)(sc_context *ctx, void *user, const char *arg);

/* Applies every default of the groups' tables to their targets. */
int sc_option_defaults(sc_context *ctx, const sc_option_group *groups);

/* Walks argv[1 .. argc-1] (argv[0] is the command, named cmd in messages).
 * "-h" and "--help" stop the walk with *help = 1 (help may be NULL: then
 * they are unknown options).  A value is the rest of "--name=VALUE" or the
 * next argument, unless that starts with "--" or is a short option of the
 * tables.  Errors, recorded in ctx (SC_EINVAL), one line each:
 *   "CMD: unknown option '--x' (see shearcast CMD --help)"
 *   "CMD: --size needs a value (WxH)"   (also "--name=" for a STRING)
 *   "CMD: unexpected argument 'x'"   (an operand while operand is NULL)
 * and the value parsers' messages, which name the option ("--threads: 0 is
 * out of range [1, 1024]").  Options are applied in the order given, so a
 * later one wins. */
int sc_option_parse(sc_context *ctx, const char *cmd, int argc, char **argv,
                    const sc_option_group *groups, sc_option_operand operand,
                    void *user, int *help);

/* Parses one option's value into its target (what sc_option_parse does
 * for "--name VALUE"); label names it in messages. */
int sc_option_set(sc_context *ctx, const sc_option *o, const char *label,
                  const char *text, void *target);

/* Finds an option by long name; NULL if absent. */
const sc_option *sc_option_find(const sc_option *table, const char *name);

/* The help text of the groups: per group its title, then one entry per
 * option, "  -o, --output FILE     help" with the help in column 25 and
 * its further lines indented to it.  Caller frees; NULL: out of memory. */
char *sc_option_help(const sc_option_group *groups);

/* A repeatable option's values, in order (sc_option_append); the strings
 * are borrowed from argv.  Free v with sc_option_list_free. */
typedef struct sc_option_list {
    const char **v;
    int n;
} sc_option_list;
void sc_option_list_free(sc_option_list *l);

/* Value parsers for the usual compound values. */
/* "WxH" into int[2], each in [p.min, p.max]. */
int sc_option_wxh(sc_context *ctx, const sc_option *o, const char *label,
                  const char *text, void *field);
/* "A,B" into double[2] (finite numbers; the metavar names them). */
int sc_option_pair(sc_context *ctx, const sc_option *o, const char *label,
                   const char *text, void *field);
/* A finite number > 0 into double. */
int sc_option_positive(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field);
/* A byte count ("512M", "2G", "1048576"; sc_parse_bytes) into size_t, at
 * least p.min. */
int sc_option_bytes(sc_context *ctx, const sc_option *o, const char *label,
                    const char *text, void *field);
/* The same into int64_t (a file offset). */
int sc_option_offset(sc_context *ctx, const sc_option *o, const char *label,
                     const char *text, void *field);
/* "AZ,EL,ROLL" (sc_view_parse) into an sc_view's angles. */
int sc_option_view(sc_context *ctx, const sc_option *o, const char *label,
                   const char *text, void *field);
/* An engine name (sc_engine_parse) into sc_engine. */
int sc_option_engine(sc_context *ctx, const sc_option *o, const char *label,
                     const char *text, void *field);
/* Appends text to an sc_option_list (repeatable options). */
int sc_option_append(sc_context *ctx, const sc_option *o, const char *label,
                     const char *text, void *field);

/* Parses a byte count: digits, optionally K, M, G or T (powers of 1024),
 * optionally followed by B or iB ("512M", "512MiB", "100B"). */
int sc_parse_bytes(sc_context *ctx, const char *text, size_t *out);

#ifdef __cplusplus
}
#endif
#endif
