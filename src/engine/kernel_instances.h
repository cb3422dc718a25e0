/* Instantiates kernel_body.h for every type, resampler and mode, and
 * defines K_FILL(table) to install them.  Generated list; included by
 * each instruction-set file after defining VW. */

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 0
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 0
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 0
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 0
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 0
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 1
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 1
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 1
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 1
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint8_t
#define KFLOAT 0
#define KTN u8
#define KRES 1
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 0
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 0
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 0
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 0
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 0
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 1
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 1
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 1
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 1
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT uint16_t
#define KFLOAT 0
#define KTN u16
#define KRES 1
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 0
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 0
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 0
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 0
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 0
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 1
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 1
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 1
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 1
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT int16_t
#define KFLOAT 0
#define KTN i16
#define KRES 1
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 0
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 0
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 0
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 0
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 0
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 1
#define KMODE 0
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 1
#define KMODE 1
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 1
#define KMODE 2
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 1
#define KMODE 3
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define KT float
#define KFLOAT 1
#define KTN f32
#define KRES 1
#define KMODE 4
#include "engine/kernel_body.h"
#undef KT
#undef KFLOAT
#undef KTN
#undef KRES
#undef KMODE

#define K_NAME_(a, b, c, d) kern_##a##_##b##_##c##_##d
#define K_NAME(a, b, c, d) K_NAME_(a, b, c, d)
#define K_FILL(t) do { \
    (t)[SC_KT_U8][0][0] = K_NAME(u8, 0, 0, VW); \
    (t)[SC_KT_U8][0][1] = K_NAME(u8, 0, 1, VW); \
    (t)[SC_KT_U8][0][2] = K_NAME(u8, 0, 2, VW); \
    (t)[SC_KT_U8][0][3] = K_NAME(u8, 0, 3, VW); \
    (t)[SC_KT_U8][0][4] = K_NAME(u8, 0, 4, VW); \
    (t)[SC_KT_U8][1][0] = K_NAME(u8, 1, 0, VW); \
    (t)[SC_KT_U8][1][1] = K_NAME(u8, 1, 1, VW); \
    (t)[SC_KT_U8][1][2] = K_NAME(u8, 1, 2, VW); \
    (t)[SC_KT_U8][1][3] = K_NAME(u8, 1, 3, VW); \
    (t)[SC_KT_U8][1][4] = K_NAME(u8, 1, 4, VW); \
    (t)[SC_KT_U16][0][0] = K_NAME(u16, 0, 0, VW); \
    (t)[SC_KT_U16][0][1] = K_NAME(u16, 0, 1, VW); \
    (t)[SC_KT_U16][0][2] = K_NAME(u16, 0, 2, VW); \
    (t)[SC_KT_U16][0][3] = K_NAME(u16, 0, 3, VW); \
    (t)[SC_KT_U16][0][4] = K_NAME(u16, 0, 4, VW); \
    (t)[SC_KT_U16][1][0] = K_NAME(u16, 1, 0, VW); \
    (t)[SC_KT_U16][1][1] = K_NAME(u16, 1, 1, VW); \
    (t)[SC_KT_U16][1][2] = K_NAME(u16, 1, 2, VW); \
    (t)[SC_KT_U16][1][3] = K_NAME(u16, 1, 3, VW); \
    (t)[SC_KT_U16][1][4] = K_NAME(u16, 1, 4, VW); \
    (t)[SC_KT_I16][0][0] = K_NAME(i16, 0, 0, VW); \
    (t)[SC_KT_I16][0][1] = K_NAME(i16, 0, 1, VW); \
    (t)[SC_KT_I16][0][2] = K_NAME(i16, 0, 2, VW); \
    (t)[SC_KT_I16][0][3] = K_NAME(i16, 0, 3, VW); \
    (t)[SC_KT_I16][0][4] = K_NAME(i16, 0, 4, VW); \
    (t)[SC_KT_I16][1][0] = K_NAME(i16, 1, 0, VW); \
    (t)[SC_KT_I16][1][1] = K_NAME(i16, 1, 1, VW); \
    (t)[SC_KT_I16][1][2] = K_NAME(i16, 1, 2, VW); \
    (t)[SC_KT_I16][1][3] = K_NAME(i16, 1, 3, VW); \
    (t)[SC_KT_I16][1][4] = K_NAME(i16, 1, 4, VW); \
    (t)[SC_KT_F32][0][0] = K_NAME(f32, 0, 0, VW); \
    (t)[SC_KT_F32][0][1] = K_NAME(f32, 0, 1, VW); \
    (t)[SC_KT_F32][0][2] = K_NAME(f32, 0, 2, VW); \
    (t)[SC_KT_F32][0][3] = K_NAME(f32, 0, 3, VW); \
    (t)[SC_KT_F32][0][4] = K_NAME(f32, 0, 4, VW); \
    (t)[SC_KT_F32][1][0] = K_NAME(f32, 1, 0, VW); \
    (t)[SC_KT_F32][1][1] = K_NAME(f32, 1, 1, VW); \
    (t)[SC_KT_F32][1][2] = K_NAME(f32, 1, 2, VW); \
    (t)[SC_KT_F32][1][3] = K_NAME(f32, 1, 3, VW); \
    (t)[SC_KT_F32][1][4] = K_NAME(f32, 1, 4, VW); \
} while (0)
