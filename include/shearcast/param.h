/* shearcast — self-describing handler parameters.
 *
 * A handler declares a NULL-name-terminated const table of sc_param.  The
 * table is the single source of truth: defaults, parsing, range checks,
 * `shearcast handlers`, the JSON the server sends and docs/handlers.md are
 * generic walks over it.
 */
#ifndef SHEARCAST_PARAM_H
#define SHEARCAST_PARAM_H

#include <stddef.h>
#include <stdint.h>
#include "error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sc_param_type {
    SC_PARAM_BOOL = 0,     /* stored as int (0/1) */
    SC_PARAM_INT,          /* stored as int */
    SC_PARAM_FLOAT,        /* stored as double */
    SC_PARAM_ENUM,         /* stored as int: index into items */
    SC_PARAM_STRING        /* stored as char * owned by the framework */
} sc_param_type;

enum {
    SC_PARAM_RUNTIME = 1u << 0,  /* may change between frames without
                                    re-initialising the handler */
    SC_PARAM_AUTO = 1u << 1,     /* FLOAT: NaN (written "auto") means "derive
                                    from the data", e.g. the window */
    SC_PARAM_ADVANCED = 1u << 2, /* for experts: hidden from short listings,
                                    folded away in the browser's Options */
    SC_PARAM_FILE = 1u << 3,     /* STRING: a value ending in ".json" names a
                                    file the handler reads (the server refuses
                                    those; inline JSON text is fine) */
    SC_PARAM_PATH = 1u << 4      /* STRING: a value without a newline names a
                                    file the handler reads (the server refuses
                                    those; text of several lines is fine) */
};

typedef struct sc_enum_item {
    const char *name;      /* NULL terminates the list */
    const char *help;
} sc_enum_item;

/* Longest STRING value (an inline colour-map preset fits). */
#define SC_PARAM_STRING_MAX 65536

typedef struct sc_param {
    const char *name;      /* stable key: [a-z0-9_]; NULL ends the table */
    const char *help;      /* one sentence */
    sc_param_type type;
    size_t offset;         /* offsetof(private state, field) */
    union { int64_t i; double d; const char *s; } def;
    double min, max;       /* inclusive (INT, FLOAT) */
    unsigned flags;
    const sc_enum_item *items;   /* ENUM choices */
    const char *label;     /* a person's name for it ("Early ray
                              termination"): what user interfaces show, the
                              protocol name in a tooltip; every handler's and
                              engine's parameter has one (tested) */
} sc_param;

/* Looks a parameter up by name; NULL if absent. */
const sc_param *sc_param_find(const sc_param *table, const char *name);
/* Number of entries of a table. */
int sc_param_count(const sc_param *table);

/* Applies every default of the table to priv (strings are strdup'ed). */
int sc_param_defaults(sc_context *ctx, const sc_param *table, void *priv);
/* Frees the strings the table owns in priv. */
void sc_param_free(const sc_param *table, void *priv);
/* Copies values of every parameter from src to dst (deep for strings). */
int sc_param_copy(sc_context *ctx, const sc_param *table, void *dst,
                  const void *src);

/* Parses text for p and stores it in priv after type and range checks.
 * owner names the handler in messages ("ea"), e.g.
 * "ea.termination: 2 is out of range [0.99, 1]". */
int sc_param_parse(sc_context *ctx, const char *owner, const sc_param *p,
                   const char *text, void *priv);
/* The same, with label naming the value in messages instead of
 * "owner.name" (the command-line options: "--threads: 0 is out of range
 * [1, 1024]"). */
int sc_param_parse_as(sc_context *ctx, const char *label, const sc_param *p,
                      const char *text, void *priv);
/* Formats the current value of p in priv ("0.5", "true", "viridis",
 * "auto"); returns the number of characters (snprintf semantics). */
int sc_param_format(const sc_param *p, const void *priv, char *buf,
                    size_t size);
/* Formats the default value of p. */
int sc_param_format_default(const sc_param *p, char *buf, size_t size);
/* "bool", "int", "float", "enum", "string". */
const char *sc_param_type_name(sc_param_type t);

/* Parses "A,B,C": 1..max comma-separated finite numbers into out; returns
 * how many, or -1 for anything else (empty, junk, more than max). */
int sc_parse_numbers(const char *text, double *out, int max);

/* Typed access for handlers and engines (no checks beyond the type). */
double sc_param_get_float(const sc_param *table, const void *priv,
                          const char *name, double fallback);

#ifdef __cplusplus
}
#endif
#endif
