/* sc_option (include/shearcast/option.h): the argv walk (--opt value,
 * --opt=value, -x value, flags, optional values, repeatable options, "--"),
 * defaults, the messages (unknown option wherever it stands, a missing
 * value, the range), the value parsers and the generated help's layout. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/shearcast.h>
#include "testutil.h"


typedef struct args {
    int size[2], threads, flag, format;
    double zoom, pair[2];
    size_t bytes;
    int64_t offset;
    const char *name;
    sc_view view;
    sc_engine engine;
    sc_option_list sets;
    const char *operands[4];
    int noperands;
} args;

static const sc_enum_item formats[] = {{"table", "t"}, {"json", "j"}, {NULL}};

#define A(f) offsetof(args, f)
static const sc_option table[] = {
    {{"size", "image size (default 8x6)", .offset = A(size), .def.s = "8x6",
      .min = 1, .max = 100}, .metavar = "WxH", .parse = sc_option_wxh},
    {{"threads", "worker threads\nsecond line", SC_PARAM_INT, A(threads), {.i = 3},
      1, 64}, .metavar = "N"},
    {{"flag", "a flag", SC_PARAM_BOOL, A(flag)}},
    {{"format", "output format", SC_PARAM_ENUM, A(format), {.i = -1}, .items = formats},
     .metavar = "[table|json]", .flags = SC_OPTION_OPTIONAL, .implicit = "table"},
    {{"zoom", "zoom", .offset = A(zoom)}, .metavar = "Z", .parse = sc_option_positive},
    {{"pair", "two numbers", .offset = A(pair)}, .metavar = "LO,HI", .parse = sc_option_pair},
    {{"bytes", "a size", .offset = A(bytes), .min = 1}, .metavar = "SIZE",
     .parse = sc_option_bytes},
    {{"offset", "an offset", .offset = A(offset)}, .metavar = "BYTES",
     .parse = sc_option_offset},
    {{"name", "a name", SC_PARAM_STRING, A(name), {.s = "none"}}, .metavar = "NAME",
     .short_name = 'n'},
    {{"view", "a view", .offset = A(view)}, .metavar = "AZ,EL,ROLL", .parse = sc_option_view},
    {{"engine", "an engine", .offset = A(engine), .def.s = "serial"}, .metavar = "E",
     .parse = sc_option_engine},
    {{"set", "repeatable", .offset = A(sets)}, .metavar = "H.P=V", .parse = sc_option_append},
    {{"hidden", "not in the help", SC_PARAM_BOOL, A(flag), .flags = SC_PARAM_ADVANCED}},
    {{NULL}}};

static int operand(sc_context *ctx, void *user, const char *arg)
{
    args *a = user;
    if (a->noperands == 4)
        return sc_error(ctx, SC_EINVAL, "too many operands");
    a->operands[a->noperands++] = arg;
    return SC_OK;
}

/* Parses the NULL-terminated words into a (defaults first); returns the
 * status, the message in ctx. */
static int parse(sc_context *ctx, args *a, int *help, const char *const *words)
{
    char *argv[32] = {"test"};
    int argc = 1;
    const sc_option_group groups[] = {{NULL, table, a}, {NULL}};
    sc_option_list_free(&a->sets);
    memset(a, 0, sizeof *a);
    memset(ctx, 0, sizeof *ctx);
    for (const char *const *w = words; *w; w++)
        argv[argc++] = (char *)*w;
    if (sc_option_defaults(ctx, groups))
        return ctx->code;
    return sc_option_parse(ctx, "test", argc, argv, groups, operand, a, help);
}

#define WORDS(...) ((const char *const[]){__VA_ARGS__, NULL})

static void expect_error(const char *const *words, const char *want)
{
    sc_context ctx;
    args a = {0};
    int help = 0;
    int rc = parse(&ctx, &a, &help, words);
    TU_CHECK(rc == SC_EINVAL, "'%s ...': status %d, expected SC_EINVAL", words[0], rc);
    TU_CHECK(strstr(ctx.msg, want) != NULL, "'%s ...': message '%s' lacks '%s'", words[0],
          ctx.msg, want);
    sc_option_list_free(&a.sets);
}

static void test_parse(void)
{
    sc_context ctx;
    args a = {0};
    int help = 0;

    TU_CHECK(parse(&ctx, &a, &help, WORDS("in")) == SC_OK, "%s", ctx.msg);
    TU_CHECK(a.size[0] == 8 && a.size[1] == 6 && a.threads == 3 && a.format == -1 &&
          !strcmp(a.name, "none") && a.engine == SC_ENGINE_SERIAL && a.noperands == 1,
          "defaults");

    /* both spellings, short names, flags, optional values, lists */
    TU_CHECK(parse(&ctx, &a, &help, WORDS("--size=64x32", "--threads", "7", "--flag",
                                       "-n", "x", "--format", "in", "--set", "a.b=1",
                                       "--set=c.d=2", "--zoom=2.5", "--pair", "-1,2",
                                       "--bytes=2K", "--offset", "16", "--view=30,20,10",
                                       "--engine=threads")) == SC_OK, "%s", ctx.msg);
    TU_CHECK(a.size[0] == 64 && a.size[1] == 32, "--size=64x32");
    TU_CHECK(a.threads == 7 && a.flag == 1 && !strcmp(a.name, "x"), "--threads, --flag, -n");
    TU_CHECK(a.format == 0 && a.noperands == 1 && !strcmp(a.operands[0], "in"),
          "--format without a value takes 'table' and leaves the operand");
    TU_CHECK(a.sets.n == 2 && !strcmp(a.sets.v[0], "a.b=1") && !strcmp(a.sets.v[1], "c.d=2"),
          "--set twice");
    TU_CHECK(a.zoom == 2.5 && a.pair[0] == -1 && a.pair[1] == 2, "--zoom, --pair -1,2");
    TU_CHECK(a.bytes == 2048 && a.offset == 16, "--bytes, --offset");
    TU_CHECK(a.view.az == 30 && a.view.el == 20 && a.view.roll == 10, "--view");
    TU_CHECK(a.engine == SC_ENGINE_THREADS, "--engine");
    TU_CHECK(parse(&ctx, &a, &help, WORDS("--format", "json", "--flag=false")) == SC_OK &&
          a.format == 1 && a.flag == 0 && a.noperands == 0, "--format json --flag=false");
    TU_CHECK(parse(&ctx, &a, &help, WORDS("--threads", "2", "--threads=5")) == SC_OK &&
          a.threads == 5, "the later option wins");

    /* "--" ends the options */
    TU_CHECK(parse(&ctx, &a, &help, WORDS("--flag", "--", "--size", "-", "-n")) == SC_OK &&
          a.noperands == 3 && !strcmp(a.operands[0], "--size") &&
          !strcmp(a.operands[2], "-n") && a.size[0] == 8, "-- ends the options");
    TU_CHECK(parse(&ctx, &a, &help, WORDS("-")) == SC_OK && a.noperands == 1, "- is an operand");

    /* help stops the walk; without a help pointer it is unknown */
    TU_CHECK(parse(&ctx, &a, &help, WORDS("--threads", "2", "--help", "--bogus")) == SC_OK &&
          help == 1, "--help");
    {
        const sc_option_group groups[] = {{NULL, table, &a}, {NULL}};
        char *argv[] = {"test", "-h", NULL};
        memset(&ctx, 0, sizeof ctx);
        TU_CHECK(sc_option_parse(&ctx, "test", 2, argv, groups, NULL, NULL, NULL) == SC_EINVAL &&
              strstr(ctx.msg, "unknown option '-h'"), "-h without help: %s", ctx.msg);
    }
    sc_option_list_free(&a.sets);

    /* the messages */
    expect_error(WORDS("in", "--bogus"), "test: unknown option '--bogus' (see shearcast test --help)");
    expect_error(WORDS("--bogus", "in"), "test: unknown option '--bogus'");
    expect_error(WORDS("--bogus=1"), "test: unknown option '--bogus' ");
    expect_error(WORDS("--siz=1x1"), "unknown option '--siz'");
    expect_error(WORDS("-q"), "unknown option '-q'");
    expect_error(WORDS("--size"), "test: --size needs a value (WxH)");
    expect_error(WORDS("--name", "--flag"), "test: --name needs a value (NAME)");
    expect_error(WORDS("--name", "-n", "x"), "test: --name needs a value");
    expect_error(WORDS("--name="), "test: --name needs a value (NAME)");
    expect_error(WORDS("--threads", "0"), "--threads: 0 is out of range [1, 64]");
    expect_error(WORDS("--threads=65"), "--threads: 65 is out of range [1, 64]");
    expect_error(WORDS("--threads", "two"), "--threads: 'two' is not an integer (range [1, 64])");
    expect_error(WORDS("--size", "0x5"), "--size '0x5': expected WxH, each 1..100");
    expect_error(WORDS("--size", "5x101"), "--size '5x101': expected WxH, each 1..100");
    expect_error(WORDS("--size", "5x"), "--size '5x'");
    expect_error(WORDS("--size", "5x5x5"), "--size '5x5x5'");
    expect_error(WORDS("--zoom", "-1"), "--zoom '-1': expected a number > 0");
    expect_error(WORDS("--zoom", "nan"), "--zoom 'nan'");
    expect_error(WORDS("--pair", "1"), "--pair '1': expected LO,HI (numbers)");
    expect_error(WORDS("--bytes", "0"), "--bytes '0': expected a size >= 1");
    expect_error(WORDS("--bytes", "12Q"), "--bytes: size '12Q': expected a number of bytes");
    expect_error(WORDS("--offset", "99999999999T"), "--offset: size '99999999999T' is too large");
    expect_error(WORDS("--format=xml"), "--format: unknown value 'xml' (valid: table, json)");
    expect_error(WORDS("--flag=maybe"), "--flag: 'maybe' is not a bool");
    expect_error(WORDS("--view", "1,2,3,4"), "--view '1,2,3,4'");
    expect_error(WORDS("--engine", "gpu"), "--engine: unknown engine 'gpu'");
    expect_error(WORDS("a", "b", "c", "d", "e"), "too many operands");
    {
        const sc_option_group groups[] = {{NULL, table, &a}, {NULL}};
        char *argv[] = {"test", "x", NULL};
        memset(&ctx, 0, sizeof ctx);
        TU_CHECK(sc_option_parse(&ctx, "test", 2, argv, groups, NULL, NULL, NULL) == SC_EINVAL &&
              strstr(ctx.msg, "test: unexpected argument 'x'"), "no operands: %s", ctx.msg);
    }
    TU_CHECK(sc_option_find(table, "zoom") == &table[4] && !sc_option_find(table, "zo"),
          "sc_option_find");
}

static void test_help(void)
{
    args a;
    int x;
    static const sc_option more[] = {
        {{"very-long-option-name", "help after two spaces", SC_PARAM_INT, A(threads),
          {.i = 0}, 0, 1}, .metavar = "N"},
        {{NULL}}};
    const sc_option_group groups[] = {{NULL, table, &a}, {"more:", more, &x}, {NULL}};
    const char *want =
        "  --size WxH            image size (default 8x6)\n"
        "  --threads N           worker threads\n"
        "                        second line\n"
        "  --flag                a flag\n"
        "  --format [table|json] output format\n"
        "  --zoom Z              zoom\n"
        "  --pair LO,HI          two numbers\n"
        "  --bytes SIZE          a size\n"
        "  --offset BYTES        an offset\n"
        "  -n, --name NAME       a name\n"
        "  --view AZ,EL,ROLL     a view\n"
        "  --engine E            an engine\n"
        "  --set H.P=V           repeatable\n"
        "\n"
        "more:\n"
        "  --very-long-option-name N  help after two spaces\n";
    char *text = sc_option_help(groups);
    TU_CHECK(text && !strcmp(text, want), "help text:\n%s\nexpected:\n%s", text ? text : "(null)",
          want);
    free(text);
}

static void test_bytes(void)
{
    static const struct { const char *text; size_t want; int ok; } cases[] = {
        {"0", 0, 1}, {"100", 100, 1}, {"100B", 100, 1}, {"4k", 4096, 1},
        {"512M", (size_t)512 << 20, 1}, {"512MiB", (size_t)512 << 20, 1},
        {"2G", (size_t)2 << 30, 1}, {"1T", (size_t)1 << 40, 1}, {"", 0, 0},
        {"-1", 0, 0}, {"1.5G", 0, 0}, {"12X", 0, 0}, {"99999999999999999999", 0, 0},
        {"16777216T", 0, 0}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        sc_context ctx = {0};
        size_t v = 7;
        int rc = sc_parse_bytes(&ctx, cases[i].text, &v);
        TU_CHECK(cases[i].ok ? rc == SC_OK && v == cases[i].want : rc == SC_EINVAL && ctx.msg[0],
              "sc_parse_bytes('%s'): rc %d, %zu", cases[i].text, rc, v);
    }
}

int main(void)
{
    test_parse();
    test_help();
    test_bytes();
    if (!tu_failures)
        printf("test_options: all passed\n");
    return tu_exit_status();
}
