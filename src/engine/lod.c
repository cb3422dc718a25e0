/* Level of detail: the picture of a volume rendered from a downsampled copy
 * (sc_volume_downsample), for frames that must be fast (the render
 * server's interactive frames under a frame-time budget).  In shear-warp
 * the intermediate image has one pixel per voxel and one slice per voxel,
 * so a copy at half the resolution costs about an eighth of the samples,
 * in every shear-warp engine alike: nothing here knows an engine. */
#include <math.h>
#include <string.h>
#include "core/internal.h"

int sc_render_coarse(sc_context *ctx, const sc_volume *full, const sc_volume *coarse,
                     sc_pipeline *p, sc_pipeline *pc, const sc_render_options *opt,
                     sc_image **out, sc_frame_stats *stats)
{
    sc_render_options o = *opt;
    double R[9], c[3], axes[9], shift[3];
    int rc;

    if (!full || !coarse || !p || !pc || !opt)
        return sc_error(ctx, SC_EINVAL, "sc_render_coarse: a volume, both "
                        "pipelines and the options are required");
    if (p == pc)
        return sc_error(ctx, SC_EINVAL, "sc_render_coarse: the coarse volume "
                        "needs a pipeline of its own (its engine caches)");
    /* commit p first: what is copied is what sc_render(full, p) would use */
    if ((rc = sc_pipeline_commit(ctx, p)) || (rc = sc_pipeline_copy(ctx, pc, p)))
        return rc;
    /* the same scale as the full volume's picture: fit zoom from its box */
    sc_volume_axes(full, o.space, axes);
    if (!(o.zoom > 0))
        o.zoom = sc_fit_zoom_axes(full->dim, axes, o.width, o.height);
    /* Coarse voxel I along an axis of n stands for full voxels f·I ..
     * f·I + f − 1 (f the spacing ratio, 2 per level), centred at full index
     * f·I + (f−1)/2; rendered centred, its box lies c = (f·m − n)/2 full
     * voxels short of where it belongs (m its dims: half a voxel per odd
     * halving).  The camera moves with it: pan − (R·A·c).xy, A the voxel
     * axes. */
    for (int a = 0; a < 3; a++) {
        double f = coarse->spacing[a] / full->spacing[a];
        shift[a] = 0.5 * (f * (double)coarse->dim[a] - (double)full->dim[a]);
        if (full->dim[a] == 1 || !isfinite(shift[a]))
            shift[a] = 0.0;
        /* the crop box counts full voxels: coarse I is full f·I + (f−1)/2 */
        o.lod_scale[a] = full->dim[a] == 1 || !(f > 0) || !isfinite(f) ? 1.0 : f;
        o.lod_offset[a] = 0.5 * (o.lod_scale[a] - 1.0);
    }
    if (opt->lod_scale[0] > 0)   /* a coarse level of a coarse level */
        for (int a = 0; a < 3; a++) {
            o.lod_offset[a] = opt->lod_scale[a] * o.lod_offset[a] + opt->lod_offset[a];
            o.lod_scale[a] *= opt->lod_scale[a];
        }
    /* in object units: the voxel axes times the shift (voxel space:
     * spacing times the shift, the one product) */
    for (int r = 0; r < 3; r++) {
        int any = 0;
        c[r] = 0.0;
        for (int a = 0; a < 3; a++)
            if (axes[3 * r + a] != 0.0 && shift[a] != 0.0) {
                c[r] = any ? c[r] + shift[a] * axes[3 * r + a] : shift[a] * axes[3 * r + a];
                any = 1;
            }
    }
    sc_view_rotation(&o.view, R);
    o.view.pan[0] -= R[0] * c[0] + R[1] * c[1] + R[2] * c[2];
    o.view.pan[1] -= R[3] * c[0] + R[4] * c[1] + R[5] * c[2];
    return sc_render(ctx, coarse, pc, &o, out, stats);
}
