/* Executes one AVX2 or one AVX-512F instruction (the argument says which; target attributes, so
 * the rest of the program is baseline code) and prints its result. qemu_test.sh runs it under
 * qemu-user CPU models without that extension: it must die of SIGILL there, or the emulator
 * does not enforce the model and the test's other runs would prove nothing. */
#include <immintrin.h>
#include <stdio.h>
#include <string.h>

__attribute__((target("avx2"))) static int Avx2(int x) {
  volatile __m256i a = _mm256_set1_epi32(x);
  const __m256i b = _mm256_add_epi32(a, a);
  return _mm256_extract_epi32(b, 3);
}

__attribute__((target("avx512f"))) static int Avx512f(int x) {
  volatile __m512i a = _mm512_set1_epi32(x);
  const __m512i b = _mm512_add_epi32(a, a);
  return _mm512_reduce_add_epi32(b);
}

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: isa_probe avx2|avx512f\n");
    return 2;
  }
  if (strcmp(argv[1], "avx2") == 0) {
    printf("%d\n", Avx2(argc)); /* 4 */
  } else if (strcmp(argv[1], "avx512f") == 0) {
    printf("%d\n", Avx512f(argc)); /* 64 */
  } else {
    fprintf(stderr, "isa_probe: unknown extension %s\n", argv[1]);
    return 2;
  }
  return 0;
}
