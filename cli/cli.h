/* shearcast command-line tool: one file per subcommand. */
#ifndef SHEARCAST_CLI_H
#define SHEARCAST_CLI_H

#include <shearcast/shearcast.h>

/* Exit statuses: 0 success, 2 bad input or usage (a one-line message on
 * stderr naming the file or option and the problem), 1 internal error. */
enum { CLI_OK = 0, CLI_FAIL = 1, CLI_BAD = 2 };

/* Subcommands: argv[0] is the subcommand name. */
int cli_render(int argc, char **argv);
int cli_info(int argc, char **argv);
int cli_slice(int argc, char **argv);
int cli_handlers(int argc, char **argv);
int cli_demo(int argc, char **argv);
int cli_bench(int argc, char **argv);
int cli_serve(int argc, char **argv);
int cli_client(int argc, char **argv);
int cli_man(int argc, char **argv);

/* The subcommands, in the order of shearcast --help; NULL name ends it. */
typedef struct cli_command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *help;
} cli_command;
extern const cli_command cli_commands[];

/* Prints "shearcast: <msg>" for the recorded error and returns the exit
 * status for its code (CLI_FAIL for SC_EINTERNAL/SC_ENOMEM/SC_ERANK, else CLI_BAD). */
int cli_report(const sc_context *ctx);
/* Prints "shearcast: " + formatted message to stderr and returns CLI_BAD. */
int cli_usage_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* Options are sc_option tables (include/shearcast/option.h), walked by
 * cli_options; the help texts are generated from them.  A subcommand (the
 * bench program too) declares a struct for its arguments, a table per
 * group of options with offsets into it, and calls cli_options with the
 * groups, their targets and an operand callback (cli_one_operand for one
 * input). */

/* Parses argv by the groups.  Returns CLI_GO to go on; CLI_OK after
 * printing the help (head, the groups' options, then tail() if given) for
 * -h/--help; CLI_BAD (or CLI_FAIL) after the one-line message. */
enum { CLI_GO = -1 };
int cli_options(const char *cmd, int argc, char **argv,
                const sc_option_group *groups, sc_option_operand operand,
                void *user, const char *head, void (*tail)(void));
/* The same without applying the tables' defaults first. */
int cli_options_given(const char *cmd, int argc, char **argv,
                      const sc_option_group *groups, sc_option_operand operand,
                      void *user, const char *head, void (*tail)(void));

/* The operand of a command that takes one (an input, a file, a URL). */
typedef struct cli_operand {
    const char *cmd, *what;   /* "render", "input": "render: more than one
                                 input ('a' and 'b')" */
    const char *value;        /* NULL: none given */
} cli_operand;
/* An sc_option_operand: user is a cli_operand. */
int cli_one_operand(sc_context *ctx, void *user, const char *arg);

/* The options of every subcommand that loads a volume, into an
 * sc_load_options: --raw, --raw-offset, --max-memory, --volume, --series. */
extern const sc_option cli_load_options[];
#define CLI_LOAD_GROUP(opts) {"volume options:", cli_load_options, (opts)}

/* What shearcast render and shearcast client share: the camera, the image
 * and the pipeline's shorthands, with the same parsers and checks.  "Not
 * given" stays visible (cli_frame_init) for the client, which sends only
 * what was given; render applies the tables' defaults over it. */
typedef struct cli_frame {
    sc_render_options ro;      /* --zoom, --pan, --engine; engine options */
    int size[2];               /* --size WxH; 0: not given */
    sc_option_list views;      /* --view, each checked; render takes the last */
    double window[2];          /* --window LO,HI; NaN: not given */
    const char *tf, *gain;     /* NULL: not given */
    const char *select[SC_STAGE_COUNT];   /* --mode, --resample, ... */
    sc_option_list sets;       /* --set H.P=V, in order */
    const char *crop;          /* --crop (region.crop); NULL: not given */
    sc_option_list clips;      /* --clip, each one plane (region.clip) */
    int composite;             /* --mpi-composite: sc_mpi_composite, -1: not given */
    double mpi_timeout;        /* --mpi-timeout SECONDS (0: none) */
} cli_frame;
extern const sc_option cli_frame_options[];
/* The engines' own options (render only), from the engine classes'
 * parameter tables (--ray-step, --threads, --generic), and
 * --mpi-composite, into the same cli_frame. */
const sc_option *cli_engine_options(void);
extern const sc_option cli_composite_options[];
/* --mpi-timeout SECONDS alone (serve), over a double. */
extern const sc_option cli_mpi_timeout_option[];
/* After the command, under MPI: when a rank was lost (sc_mpi_failure),
 * prints the failure on the rank that reports it (a rank past 0 writes to
 * the stderr it had before main silenced it) and ends the job with
 * MPI_Abort(status); returns otherwise. */
void cli_mpi_end(int status);
/* The end of the help of render and client: the engines. */
void cli_print_engines(void);
void cli_frame_init(cli_frame *f);
void cli_frame_free(cli_frame *f);
/* The --clip planes joined as region.clip takes them, checked (at most 6). */
int cli_frame_clip_text(sc_context *ctx, const cli_frame *f, char *buf, size_t size);
/* Applies the shorthands to a pipeline in the render command's order:
 * selections, --tf, --window, --gain, then every --set, so an explicit
 * --set wins.  The error names the option. */
int cli_frame_pipeline(sc_context *ctx, sc_pipeline *p, const cli_frame *f);
/* With the labels classifier and no labels.table: the table beside the
 * volume file (sc_labels_beside: mricron's aal.nii.gz and aal.nii.txt),
 * set and committed; nothing otherwise. */
int cli_labels_beside(sc_context *ctx, sc_pipeline *p, const char *volume_path);

/* shearcast render --turntable N (cli/turntable.c): its options over a
 * cli_turntable, the check of -o against them (a .webp animation or a
 * frame pattern; the start view anterior when no --view was given), and
 * the N frames rendered with one pipeline and written. */
typedef struct cli_turntable {
    int frames;                /* --turntable N; 0: one frame, no turntable */
    double fps;                /* --fps; 0: not given (25) */
    int print_views;           /* --print-views */
    int pattern;               /* -o is a frame pattern (set by the check) */
} cli_turntable;
extern const sc_option cli_turntable_options[];
int cli_turntable_check(cli_turntable *t, const char *out, sc_image_format fmt,
                        int views_given, sc_view *view);
int cli_turntable_run(sc_context *ctx, const cli_turntable *t, const sc_volume *vol,
                      sc_pipeline *p, const sc_render_options *ro, const char *out,
                      const sc_write_options *wopt);

#endif
