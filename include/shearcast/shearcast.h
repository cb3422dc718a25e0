/* shearcast — distributed shear-warp volume rendering.  The whole public
 * API; see docs/ for the conventions and the architecture. */
#ifndef SHEARCAST_SHEARCAST_H
#define SHEARCAST_SHEARCAST_H

#define SC_VERSION "0.1.0"

#include "error.h"
#include "volume.h"
#include "image.h"
#include "view.h"
#include "param.h"
#include "option.h"
#include "handler.h"
#include "colormap.h"
#include "render.h"
#include "preset.h"
#include "io.h"
#include "slice.h"
#include "labels.h"
#include "state.h"

#endif
