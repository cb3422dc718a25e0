/* The benchmark program's entry point, the one symbol of bench/ that
 * `shearcast bench` (cli/bench.c) calls; bench/README.md describes it. */
#ifndef SHEARCAST_BENCH_H
#define SHEARCAST_BENCH_H

/* argv[0] is the subcommand's name ("bench").  Returns the exit status:
 * 0 success, 2 bad input or usage (one line on stderr), 1 internal error. */
int bench_main(int argc, char **argv);

#endif
