/* The window every classifier shares (CONTRACT.md "Values"). */
#include "core/internal.h"

void sc_window_resolve(sc_window *w, const sc_volume *vol)
{
    double lo = isnan(w->lo) ? vol->vmin : w->lo;
    double hi = isnan(w->hi) ? vol->vmax : w->hi;
    w->flo = (float)lo;
    w->step = (hi == lo);
    w->scale = w->step ? 0.0f : (float)(1.0 / (hi - lo));
}
