/* Several views in one MPI job, for tests/cli_mpi.sh: the mpi-columns
 * engine keeps each rank's columns between frames and re-tiles them when
 * the principal axis changes (by default with the MPI_Alltoallv
 * transposition), which `shearcast render` (one view a run) never does.
 *
 *   mpirun -n N mpi_views [--refetch] [--sessions] [--raw SPEC [--raw-offset B]]
 *       [--mode M] [--size WxH] [--threads T] INPUT PREFIX VIEW...
 *
 * --sessions: rank 0 renders the frames with two pipelines in turn (as
 * serve does with two sessions) while the other ranks use one, so the
 * ranks' cached columns can come from different frames.
 *
 * Rank 0 writes PREFIX-<i>.png for the i-th VIEW and prints one line a
 * frame: "frame I axis A retiled R transposed T fetch_ms MS".  Exit 2 with
 * rank 0's message on an error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/shearcast.h>
#include <shearcast/mpi.h>

static int fail(const sc_context *ctx)
{
    if (sc_mpi_rank() == 0)
        fprintf(stderr, "mpi_views: %s\n", ctx->msg[0] ? ctx->msg : sc_strerror(ctx->code));
    sc_mpi_finalize();
    return 2;
}

int main(int argc, char **argv)
{
    sc_context ctx = {0};
    sc_load_options lo = {0};
    sc_render_options ro;
    sc_pipeline *pipes[2] = {NULL, NULL};
    int sessions = 0;
    sc_volume *vol = NULL;
    sc_image *img = NULL;
    const char *mode = "mip";
    int i = 1;

    memset(&ro, 0, sizeof ro);
    ro.engine = SC_ENGINE_MPI_COLUMNS;
    ro.width = 97;
    ro.height = 83;
    ro.threads = 1;
    if (sc_mpi_init(&argc, &argv, 1)) {
        fprintf(stderr, "mpi_views: MPI_Init failed\n");
        return 1;
    }
    for (; i < argc && !strncmp(argv[i], "--", 2); i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : "";
        if (!strcmp(a, "--refetch")) {
            sc_mpi_set_retile(SC_MPI_RETILE_REFETCH);
            continue;
        }
        if (!strcmp(a, "--sessions")) {
            sessions = sc_mpi_rank() == 0;
            continue;
        }
        if (!strcmp(a, "--raw"))
            lo.raw = v;
        else if (!strcmp(a, "--raw-offset"))
            lo.raw_offset = strtoll(v, NULL, 10);
        else if (!strcmp(a, "--mode"))
            mode = v;
        else if (!strcmp(a, "--threads"))
            ro.threads = atoi(v);
        else if (!strcmp(a, "--size") && sscanf(v, "%dx%d", &ro.width, &ro.height) == 2)
            ;
        else {
            sc_error(&ctx, SC_EINVAL, "bad option %s", a);
            return fail(&ctx);
        }
        i++;
    }
    if (argc - i < 3) {
        sc_error(&ctx, SC_EINVAL, "usage: mpi_views [options] INPUT PREFIX VIEW...");
        return fail(&ctx);
    }
    const char *input = argv[i], *prefix = argv[i + 1];
    if (sc_mpi_volume_load(&ctx, input, &lo, &vol))
        return fail(&ctx);
    for (int q = 0; q < 2; q++)
        if (sc_pipeline_create(&ctx, &pipes[q]) ||
            sc_pipeline_select(&ctx, pipes[q], SC_INTEGRATE, mode) ||
            sc_pipeline_commit(&ctx, pipes[q]))
            return fail(&ctx);
    for (int k = i + 2, frame = 0; k < argc; k++, frame++) {
        sc_frame_stats st;
        sc_mpi_frame_report fr;
        sc_mpi_rank_report rr[64];
        char path[4096];
        sc_pipeline *p = pipes[sessions ? frame % 2 : 0];
        if (sc_view_parse(&ctx, argv[k], &ro.view) || sc_render(&ctx, vol, p, &ro, &img, &st))
            return fail(&ctx);
        int n = sc_mpi_last_frame_report(&fr, rr, 64);
        if (sc_mpi_rank() != 0)
            continue;
        double fetch = 0.0;
        for (int r = 0; r < n && r < 64; r++)
            if (rr[r].fetch_ms > fetch)
                fetch = rr[r].fetch_ms;
        snprintf(path, sizeof path, "%s-%d.png", prefix, frame);
        if (sc_png_write(&ctx, path, img))
            return fail(&ctx);
        printf("frame %d axis %d retiled %d transposed %d fetch_ms %.3f\n", frame, fr.axis,
               fr.retiled, fr.transposed, fetch);
    }
    sc_image_destroy(&img);
    sc_pipeline_destroy(&pipes[0]);
    sc_pipeline_destroy(&pipes[1]);
    sc_volume_destroy(&vol);
    sc_mpi_finalize();
    return 0;
}
