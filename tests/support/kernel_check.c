/* Every SIMD kernel against the scalar kernel on random spans of odd
 * lengths, edges included: the same bits are expected.  Needs only the
 * kernels, so it also runs on its own (scripts/check-neon, under qemu). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "kernel_check.h"

int sc_check_kernels(int trials, int *compared_out, FILE *log)
{
    enum { NX = 203, NY = 7, NZ = 3 };
    static uint8_t d8[NX * NY * NZ];
    static uint16_t d16[NX * NY * NZ];
    static int16_t di16[NX * NY * NZ];
    static float df[NX * NY * NZ];
    static float tables[8 * SC_TF_TABLE], spec[SC_SPEC_TABLE];
    static float pre[4 * SC_PRE_TABLE * SC_PRE_TABLE];
    static int16_t grad[3][NX * NY * NZ];
    const void *data[SC_KT_COUNT] = {d8, d16, di16, df};
    unsigned seed = 12345;
    int compared = 0, bad = 0;
    for (int i = 0; i < NX * NY * NZ; i++) {
        seed = seed * 1103515245u + 12345u;
        d8[i] = (uint8_t)(seed >> 24);
        d16[i] = (uint16_t)(seed >> 16);
        di16[i] = (int16_t)(seed >> 16);
        df[i] = (float)((seed >> 8) & 0xffff) / 300.0f - 50.0f;
    }
    for (int q = 0; q < 3; q++)
        for (int i = 0; i < NX * NY * NZ; i++) {
            seed = seed * 1103515245u + 12345u;
            /* some voxels without a gradient, some with huge ones */
            grad[q][i] = i % 11 == 0 ? 0 : (int16_t)(seed >> 16);
        }
    for (int i = 0; i < 4 * SC_PRE_TABLE * SC_PRE_TABLE; i++)
        pre[i] = (float)(i % 89) / 300.0f;
    for (int k = 0; k < SC_SPEC_TABLE; k++)
        spec[k] = 0.3f * powf((float)k / (SC_SPEC_TABLE - 1), 20.0f);
    for (int i = 0; i < 8 * SC_TF_TABLE; i += 4) {
        float a = (float)(i % 97) / 200.0f;
        tables[i] = a * 0.3f; tables[i + 1] = a * 0.6f; tables[i + 2] = a; tables[i + 3] = a;
        /* transparent below t 0.2 and above 0.8, as a lit kernel's t_vis
         * says (kernel.c computes it so from the table) */
        int k = (i / 4) % SC_TF_TABLE;
        if (k < SC_TF_TABLE / 5 || k > 4 * SC_TF_TABLE / 5)
            tables[i] = tables[i + 1] = tables[i + 2] = tables[i + 3] = 0.0f;
    }
    const float t_lo = (float)(SC_TF_TABLE / 5 - 1) / (SC_TF_TABLE - 1);
    const float t_hi = (float)(4 * SC_TF_TABLE / 5 + 1) / (SC_TF_TABLE - 1);
    for (int isa = SC_ISA_SSE2; isa < SC_ISA_COUNT; isa++)
        for (int type = 0; type < SC_KT_COUNT; type++)
            for (int res = 0; res < SC_KR_COUNT; res++)
                for (int mode = 0; mode < SC_KM_COUNT; mode++) {
                    sc_span_fn ref = sc_kernel_get(SC_ISA_SCALAR, type, res, mode);
                    sc_span_fn fn = sc_kernel_get((sc_isa)isa, type, res, mode);
                    if (!fn)
                        continue;     /* not on this CPU */
                    if (!ref) {
                        fprintf(log, "no scalar kernel %d/%d/%d\n", type, res, mode);
                        bad++;
                    }
                    for (int trial = 0; trial < trials && ref; trial++) {
                        sc_kernel_frame kf = {0};
                        float acc_a[4 * NX], acc_b[4 * NX];
                        sc_span sp;
                        seed = seed * 1103515245u + 12345u;
                        kf.data = data[type];
                        kf.n0 = NX;
                        kf.n1 = NY;
                        kf.slope = type == SC_KT_F32 ? 1.0f : (trial % 3 ? 0.5f : -1.0f);
                        kf.inter = (float)(trial % 5) - 2.0f;
                        kf.win.flo = type == SC_KT_U8 ? 20.0f : -100.0f;
                        kf.win.scale = type == SC_KT_U8 ? 1.0f / 180 : 1.0f / 30000;
                        kf.win.step = trial % 7 == 0;
                        kf.stop = trial % 2 ? 0.95f : 2.0f;
                        kf.full_length = 1.0f;
                        kf.table[0] = tables;
                        kf.table[1] = tables + 4 * SC_TF_TABLE;
                        for (int q = 0; q < 3; q++) {
                            kf.grad[q] = grad[q];
                            kf.gd[q] = 0.5f + 0.25f * (float)q;
                            kf.l[q] = q == 2 ? 0.8f : -0.3f;
                            kf.hv[q] = q == 1 ? 0.7f : 0.2f;
                        }
                        kf.ambient = 0.3f;
                        kf.diffuse = 0.7f;
                        kf.tiny = trial % 3 ? 1e4f : 0.0f;
                        kf.two_sided = trial % 2;
                        kf.spec = spec;
                        /* gradient opacity on a third of the trials, with
                         * lanes below, inside and above its ramp */
                        kf.gop = trial % 3 == 1;
                        kf.go_lo = 0.1f;
                        kf.go_k = 2.5f;
                        kf.go_norm = 1.0f / 20000.0f;
                        /* pre-integrated: a shear whose front slice is up
                         * to a voxel off, either direction */
                        kf.pre = pre;
                        kf.shear[0] = (double)((seed >> 5) % 200) / 100.0 - 1.0;
                        kf.shear[1] = (double)((seed >> 9) % 200) / 100.0 - 1.0;
                        kf.trans[0] = 0.37;
                        kf.trans[1] = -0.61;
                        kf.nz = NZ;
                        kf.z_step = trial % 2 ? 1 : -1;
                        kf.z_first = kf.z_step > 0 ? 0 : NZ - 1;
                        kf.t_vis[0] = trial % 5 ? t_lo : -1.0f;
                        kf.t_vis[1] = trial % 5 ? t_hi : 2.0f;
                        sp.z = (int64_t)(seed % NZ);
                        sp.yi = (int64_t)((seed >> 4) % (NY + 1)) - 1;
                        sp.xi = (int64_t)((seed >> 8) % 40) - 1;   /* edges too */
                        sp.n = 1 + (int)((seed >> 12) % (NX - 40));
                        if (sp.xi + sp.n > NX) sp.n = NX - (int)sp.xi;
                        sp.wx = (float)((seed >> 3) % 1000) / 1000.0f;
                        sp.wy = (float)((seed >> 13) % 1000) / 1000.0f;
                        for (int i = 0; i < 4 * NX; i++)
                            acc_a[i] = acc_b[i] = (float)((i * 7) % 13) / 26.0f;
                        ref(&kf, &sp, trial % 4 ? 1.0f : 0.5f, acc_a);
                        fn(&kf, &sp, trial % 4 ? 1.0f : 0.5f, acc_b);
                        compared++;
                        if (memcmp(acc_a, acc_b, sizeof acc_a)) {
                            bad++;
                            fprintf(log, "%s kernel type %d res %d mode %d differs from "
                                    "scalar (n %d xi %lld)\n", sc_isa_name((sc_isa)isa),
                                    type, res, mode, sp.n, (long long)sp.xi);
                        }
                    }
                }
    *compared_out = compared;
    return bad;
}

