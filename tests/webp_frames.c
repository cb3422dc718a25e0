/* tests/webp_frames.c: decodes a WebP (a still or an animation) with
 * libwebp's own decoder (libwebpdemux's WebPAnimDecoder: every frame as the
 * whole canvas, blended as a player shows it) into numbered 8-bit RGB PNGs
 * (the library's writer, so a frame equal to `shearcast render`'s PNG is
 * the same bytes), and prints one line a frame: "K TIMESTAMP_MS OPAQUE"
 * (OPAQUE 1 when every pixel's alpha is 255), after "frames N loop L WxH".
 * cli_turntable.sh compares the frames with `shearcast render --view`.
 *   webp_frames IN.webp OUT_PATTERN (e.g. dir/%03d.png) */
#include <shearcast/shearcast.h>
#include <webp/demux.h>

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    sc_context ctx = {0};
    WebPAnimDecoderOptions opt;
    WebPAnimDecoder *dec;
    WebPAnimInfo info;
    WebPData data;
    FILE *fp;
    long size;
    uint8_t *bytes;
    int k = 0;
    if (argc != 3) {
        fprintf(stderr, "usage: webp_frames IN.webp OUT_PATTERN\n");
        return 2;
    }
    if (!(fp = fopen(argv[1], "rb")) || fseek(fp, 0, SEEK_END) || (size = ftell(fp)) < 0 ||
        fseek(fp, 0, SEEK_SET) || !(bytes = malloc((size_t)size + 1)) ||
        fread(bytes, 1, (size_t)size, fp) != (size_t)size) {
        fprintf(stderr, "webp_frames: %s: cannot read\n", argv[1]);
        return 1;
    }
    fclose(fp);
    data.bytes = bytes;
    data.size = (size_t)size;
    if (!WebPAnimDecoderOptionsInit(&opt))
        return 1;
    opt.color_mode = MODE_RGBA;
    opt.use_threads = 0;
    if (!(dec = WebPAnimDecoderNew(&data, &opt)) || !WebPAnimDecoderGetInfo(dec, &info)) {
        fprintf(stderr, "webp_frames: %s: not a WebP libwebp decodes\n", argv[1]);
        return 1;
    }
    printf("frames %u loop %u %ux%u\n", info.frame_count, info.loop_count, info.canvas_width,
           info.canvas_height);
    while (WebPAnimDecoderHasMoreFrames(dec)) {
        uint8_t *rgba;
        int ts, opaque = 1;
        sc_image *img;
        char path[4096];
        if (!WebPAnimDecoderGetNext(dec, &rgba, &ts)) {
            fprintf(stderr, "webp_frames: %s: frame %d does not decode\n", argv[1], k);
            return 1;
        }
        if (sc_image_create(&ctx, (int)info.canvas_width, (int)info.canvas_height, &img)) {
            fprintf(stderr, "webp_frames: %s\n", ctx.msg);
            return 1;
        }
        for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; i++) {
            for (int c = 0; c < 3; c++)
                img->px[3 * i + c] = (float)rgba[4 * i + c] / 255.0f;
            opaque &= rgba[4 * i + 3] == 255;
        }
        if (sc_frame_path(&ctx, argv[2], k, path, sizeof path) ||
            sc_png_write(&ctx, path, img)) {
            fprintf(stderr, "webp_frames: %s\n", ctx.msg);
            return 1;
        }
        sc_image_destroy(&img);
        printf("%d %d %d\n", k, ts, opaque);
        k++;
    }
    WebPAnimDecoderDelete(dec);
    free(bytes);
    return 0;
}
