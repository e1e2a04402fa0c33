/* One core's fp32 fused multiply-add peak, GFLOP/s, at the widest vector the compiler
 * targets: ten independent FMA chains, 16-wide (AVX-512) where __AVX512F__ is defined,
 * else 8-wide (AVX2), nothing loaded or stored inside the loop (ten chains cover the FMA
 * latency on any x86-64 core). No matmul can run faster on this core.
 * Build and run: gcc -O2 -march=native fma_peak.c -o fma_peak && ./fma_peak [seconds]
 * Prints: GFLOP/s, a sink value (keeps the chains live), the vector width in floats. */
#include <immintrin.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#ifdef __AVX512F__
#define WIDTH 16
typedef __m512 vec;
#define SET1 _mm512_set1_ps
#define FMADD _mm512_fmadd_ps
#define STOREU _mm512_storeu_ps
#else
#define WIDTH 8
typedef __m256 vec;
#define SET1 _mm256_set1_ps
#define FMADD _mm256_fmadd_ps
#define STOREU _mm256_storeu_ps
#endif

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); /* CPU time: the host may be shared */
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    double seconds = argc > 1 ? atof(argv[1]) : 1.0;
    vec acc[10];
    const vec b = SET1(1.0000001f), c = SET1(1e-7f);
    for (int i = 0; i < 10; i++) acc[i] = SET1((float)i);
    long rounds = 0;
    double t0 = now(), elapsed;
    do {
        for (long k = 0; k < 1000000; k++) {
#pragma GCC unroll 10
            for (int i = 0; i < 10; i++) acc[i] = FMADD(acc[i], b, c);
        }
        rounds++;
    } while ((elapsed = now() - t0) < seconds);
    float sink[WIDTH], total = 0.0f;
    for (int i = 0; i < 10; i++) {
        STOREU(sink, acc[i]);
        total += sink[0];
    }
    /* 10 chains x WIDTH lanes x 2 FLOP per FMA, per inner iteration */
    printf("%.3f %g %d\n", rounds * 1e6 * 10 * WIDTH * 2 / elapsed / 1e9, (double)total, WIDTH);
    return 0;
}
