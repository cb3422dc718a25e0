/* The table of built-in handlers.  Adding a handler: write its file and add
 * it here; the CLI, the JSON handler list and the docs pick it up. */
#include <string.h>
#include <shearcast/handler.h>

extern const sc_handler_class sc_resample_nearest, sc_resample_bilinear;
extern const sc_handler_class sc_classify_window, sc_classify_ramp,
    sc_classify_lut, sc_classify_labels;
extern const sc_handler_class sc_shade_none, sc_shade_phong;
extern const sc_handler_class sc_integrate_xray, sc_integrate_mip,
    sc_integrate_ea, sc_integrate_minip, sc_integrate_average;
extern const sc_handler_class sc_warp_nearest, sc_warp_bilinear;

/* Order matters: the first handler of each stage is its default. */
static const sc_handler_class *const registry[] = {
    &sc_resample_bilinear, &sc_resample_nearest,
    &sc_classify_window,   &sc_classify_ramp,    &sc_classify_lut,
    &sc_classify_labels,
    &sc_shade_none,        &sc_shade_phong,
    &sc_integrate_mip,     &sc_integrate_xray,   &sc_integrate_ea,
    &sc_integrate_minip,   &sc_integrate_average,
    &sc_warp_bilinear,     &sc_warp_nearest,
    NULL,
};

const sc_handler_class *const *sc_handler_classes(void)
{
    return registry;
}

const sc_handler_class *sc_handler_class_find(sc_stage stage, const char *name)
{
    for (const sc_handler_class *const *c = registry; *c; c++)
        if ((*c)->stage == stage && strcmp((*c)->name, name) == 0)
            return *c;
    return NULL;
}

const char *sc_stage_name(sc_stage s)
{
    static const char *const names[SC_STAGE_COUNT] = {
        "resample", "classify", "shade", "integrate", "warp"};
    return (unsigned)s < SC_STAGE_COUNT ? names[s] : "invalid";
}
