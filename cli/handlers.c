/* shearcast handlers [--json]: the handler list, a generic walk over the
 * registry and the parameter tables. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"

static void print_param(const sc_param *p)
{
    char def[64];
    sc_param_format_default(p, def, sizeof def);
    printf("      %-13s %-6s default %-8s", p->name, sc_param_type_name(p->type),
           def[0] ? def : "\"\"");
    if (p->type == SC_PARAM_INT || p->type == SC_PARAM_FLOAT)
        printf(" range [%g, %g]%s", p->min, p->max,
               (p->flags & SC_PARAM_AUTO) ? " or auto" : "");
    if (p->type == SC_PARAM_ENUM) {
        printf(" choices");
        for (int i = 0; p->items && p->items[i].name; i++)
            printf("%s%s", i ? "|" : " ", p->items[i].name);
    }
    printf("%s\n        %s\n", (p->flags & SC_PARAM_RUNTIME) ? "" : " (re-initialises)",
           p->help);
}

int cli_handlers(int argc, char **argv)
{
    int json = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--json"))
            json = 1;
        else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            printf("usage: shearcast handlers [--json]\n"
                   "Lists every handler of every stage with its parameters "
                   "(name, type, default, range or choices, help).\n"
                   "Set one with: shearcast render ... --set HANDLER.PARAM=VALUE\n");
            return CLI_OK;
        } else
            return cli_usage_error("handlers: unknown option '%s'", argv[i]);
    }
    if (json) {
        sc_context ctx = {0};
        char *text;
        if (sc_handlers_json(&ctx, &text))
            return cli_report(&ctx);
        printf("%s\n", text);
        free(text);
        return CLI_OK;
    }
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        int first = 1;
        printf("%s:\n", sc_stage_name((sc_stage)s));
        for (const sc_handler_class *const *c = sc_handler_classes(); *c; c++) {
            if ((int)(*c)->stage != s)
                continue;
            printf("  %-10s %s%s\n", (*c)->name, (*c)->help,
                   first ? " [default]" : "");
            first = 0;
            for (const sc_param *p = (*c)->params; p && p->name; p++)
                print_param(p);
        }
    }
    printf("\nSet a parameter with --set HANDLER.PARAM=VALUE (or "
           "STAGE.HANDLER.PARAM=VALUE).\n");
    return CLI_OK;
}
