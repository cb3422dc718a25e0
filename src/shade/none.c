/* src/shade: the shaders (none, phong): light on the classified colours.
 *
 * shade/none: colours as classified, no lighting. */
#include "core/internal.h"

const sc_handler_class sc_shade_none = {
    .name = "none",
    .stage = SC_SHADE,
    .help = "no lighting: colours as classified",
};
