/* The error context: one recorded error, never printed by the library. */
#include <shearcast/error.h>

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int sc_error(sc_context *ctx, int code, const char *fmt, ...)
{
    if (ctx) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(ctx->msg, sizeof ctx->msg, fmt, ap);
        va_end(ap);
        ctx->code = code;
    }
    return code;
}

int sc_error_prefix(sc_context *ctx, const char *prefix)
{
    char tmp[SC_MSG_MAX];
    if (!ctx)
        return SC_EINTERNAL;
    snprintf(tmp, sizeof tmp, "%s: %s", prefix, ctx->msg);
    memcpy(ctx->msg, tmp, sizeof tmp);
    return ctx->code;
}

void sc_error_clear(sc_context *ctx)
{
    if (ctx) {
        ctx->code = SC_OK;
        ctx->msg[0] = '\0';
    }
}

const char *sc_strerror(int code)
{
    switch (code) {
    case SC_OK: return "ok";
    case SC_EINVAL: return "invalid argument";
    case SC_EIO: return "input/output error";
    case SC_EFORMAT: return "malformed file";
    case SC_EUNSUPPORTED: return "unsupported";
    case SC_ELIMIT: return "limit exceeded";
    case SC_ENOMEM: return "out of memory";
    case SC_EINTERNAL: return "internal error";
    case SC_EFORBIDDEN: return "forbidden";
    case SC_ERANK: return "an MPI rank was lost";
    default: return "unknown error";
    }
}
