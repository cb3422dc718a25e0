/* shearcast — status codes and the error context.
 *
 * Every library function that can fail takes an sc_context * as its first
 * argument and returns an int status (SC_OK or one of the codes below).  The
 * error is recorded once, where it happens, with the message a user needs;
 * callers only propagate the status.  The library never prints and never
 * exits.
 */
#ifndef SHEARCAST_ERROR_H
#define SHEARCAST_ERROR_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    SC_OK = 0,
    SC_EINVAL = 1,       /* bad argument or option value */
    SC_EIO = 2,          /* file cannot be opened, read or written */
    SC_EFORMAT = 3,      /* file content is malformed or truncated */
    SC_EUNSUPPORTED = 4, /* valid but not supported (datatype, encoding) */
    SC_ELIMIT = 5,       /* exceeds a size or memory limit */
    SC_ENOMEM = 6,       /* allocation failed */
    SC_EINTERNAL = 7,    /* a bug: should never happen */
    SC_EFORBIDDEN = 8,   /* names a file the caller may not read (a jail) */
    SC_ERANK = 9         /* an MPI rank stopped answering or ended (the job
                            cannot go on: see sc_mpi_failure) */
};

#define SC_MSG_MAX 1024

/* Owned by the caller; one per thread of control.  Plain struct so it can
 * live on the stack: sc_context ctx = {0}; */
typedef struct sc_context {
    int code;              /* status of the last recorded error, SC_OK if none */
    char msg[SC_MSG_MAX];  /* human-readable message of the last error */
} sc_context;

/* Records an error (printf-style message) and returns code, so callers can
 * write `return sc_error(ctx, SC_EINVAL, "...", ...);`.  ctx may be NULL. */
int sc_error(sc_context *ctx, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Prefixes the recorded message with "prefix: " (e.g. a file name) and
 * returns the recorded code. */
int sc_error_prefix(sc_context *ctx, const char *prefix);

/* Clears the recorded error. */
void sc_error_clear(sc_context *ctx);

/* Name of a status code ("invalid argument", ...). Never NULL. */
const char *sc_strerror(int code);

#ifdef __cplusplus
}
#endif
#endif
