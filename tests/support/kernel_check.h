/* The SIMD-against-scalar kernel check (tests/support/kernel_check.c). */
#ifndef SC_KERNEL_CHECK_H
#define SC_KERNEL_CHECK_H

#include <stdio.h>
#include "engine/kernel.h"

/* Compares every available instruction set's kernels with the scalar ones
 * on `trials` random spans per combination; returns the number of
 * mismatches (each described on log) and sets *compared. */
int sc_check_kernels(int trials, int *compared, FILE *log);

#endif
