/* render INPUT OUTPUT.png: load a volume, set up a pipeline, render one
 * frame, write it as a PNG — the shortest honest use of the shearcast API
 * (docs/library.md).  With the defaults of `shearcast render`: a 512x512
 * image, the threads engine on every core, view 0,0,0 with the volume
 * fitted, the default handlers (bilinear resampling, the window over the
 * data range, maximum intensity), so its PNG is byte for byte the one
 * `shearcast render INPUT -o OUTPUT.png` writes.
 *
 *   cc render.c $(pkg-config --cflags --libs shearcast) -o render
 */
#include <stdio.h>
#include <shearcast/shearcast.h>

int main(int argc, char **argv)
{
    sc_context ctx = {0};      /* the last error's code and message */
    sc_volume *vol = NULL;
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    sc_render_options opt = {.engine = SC_ENGINE_THREADS, .width = 512, .height = 512};
    int rc;

    if (argc != 3) {
        fprintf(stderr, "usage: render INPUT OUTPUT.png\n");
        return 2;
    }
    rc = sc_volume_load(&ctx, argv[1], NULL, &vol) ||
         sc_pipeline_create(&ctx, &p) ||
         sc_render(&ctx, vol, p, &opt, &img, NULL) ||
         sc_png_write(&ctx, argv[2], img);
    if (rc)
        fprintf(stderr, "render: %s\n", ctx.msg);
    sc_image_destroy(&img);
    sc_pipeline_destroy(&p);
    sc_volume_destroy(&vol);
    return rc ? 1 : 0;
}
