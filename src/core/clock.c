/* sc_now_ns: the monotonic clock every frame and handler time is read from
 * (engines, the reference ray caster, the server, the bench). */
#include <time.h>
#include <shearcast/render.h>

uint64_t sc_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}
