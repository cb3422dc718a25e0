/* shearcast bench: the benchmark program lives in bench/ (bench/README.md,
 * the static library shearcast_bench); this is its entry in the CLI. */
#include "bench.h"
#include "cli.h"

int cli_bench(int argc, char **argv)
{
    return bench_main(argc, argv);
}
