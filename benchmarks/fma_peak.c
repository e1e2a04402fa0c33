/* One core's fp32 fused multiply-add peak, GFLOP/s: ten independent 8-wide FMA chains
 * (enough to cover the FMA latency on any x86-64 core with AVX2), nothing loaded or
 * stored inside the loop. No matmul can run faster on this core.
 * Build and run: gcc -O2 -mavx2 -mfma fma_peak.c -o fma_peak && ./fma_peak [seconds] */
#include <immintrin.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    double seconds = argc > 1 ? atof(argv[1]) : 1.0;
    __m256 acc[10];
    const __m256 b = _mm256_set1_ps(1.0000001f), c = _mm256_set1_ps(1e-7f);
    for (int i = 0; i < 10; i++) acc[i] = _mm256_set1_ps((float)i);
    long rounds = 0;
    double t0 = now(), elapsed;
    do {
        for (long k = 0; k < 1000000; k++) {
#pragma GCC unroll 10
            for (int i = 0; i < 10; i++) acc[i] = _mm256_fmadd_ps(acc[i], b, c);
        }
        rounds++;
    } while ((elapsed = now() - t0) < seconds);
    float sink[8], total = 0.0f;
    for (int i = 0; i < 10; i++) {
        _mm256_storeu_ps(sink, acc[i]);
        total += sink[0];
    }
    /* 10 chains x 8 lanes x 2 FLOP per FMA, per inner iteration */
    printf("%.3f %g\n", rounds * 1e6 * 10 * 8 * 2 / elapsed / 1e9, (double)total);
    return 0;
}
