/* Saved sessions (include/shearcast/state.h): the input is a session
 * document.  Parsed (without a folder, so no path is touched); a failure
 * has a message.  A document that parses is staged on a pipeline that
 * reads no files (the server's) and committed; the state is then written
 * back (sc_state_format), and that document must parse and write back to
 * the same text: the serializer and the parser agree on everything the
 * parser accepts. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/shearcast.h>
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    sc_context ctx = {0};
    sc_state *st = NULL, *back = NULL;
    sc_pipeline *p = NULL;
    char *text = NULL, *again = NULL;
    int rc = sc_state_parse(&ctx, "fuzz.json", (const char *)data, size, NULL, &st);
    if (fuzz_verbose())
        fprintf(stderr, "fuzz: parse: %s\n", rc ? ctx.msg : "ok");
    if (rc) {
        if (!ctx.msg[0] || st)
            fuzz_fail("parse failed (%d) without a message, or with a state", rc);
        return 0;
    }
    if (sc_pipeline_create(&ctx, &p))
        fuzz_fail("pipeline: %s", ctx.msg);
    sc_pipeline_forbid_files(p, 1);
    rc = sc_state_apply(&ctx, st, p, "fuzz.json");
    if (!rc)
        rc = sc_pipeline_commit(&ctx, p);
    if (rc && !ctx.msg[0])
        fuzz_fail("apply failed (%d) without a message", rc);
    if (fuzz_verbose())
        fprintf(stderr, "fuzz: apply: %s\n", rc ? ctx.msg : "ok");
    if (sc_state_format(&ctx, st, NULL, &text))
        fuzz_fail("format of a parsed document: %s", ctx.msg);
    if (sc_state_parse(&ctx, "again.json", text, strlen(text), NULL, &back))
        fuzz_fail("the written document does not parse: %s\n%s", ctx.msg, text);
    if (sc_state_format(&ctx, back, NULL, &again) || strcmp(text, again))
        fuzz_fail("the written document reads back differently:\n%s\n---\n%s", text,
                  again ? again : ctx.msg);
    free(text);
    free(again);
    sc_state_destroy(&st);
    sc_state_destroy(&back);
    sc_pipeline_destroy(&p);
    return 0;
}
