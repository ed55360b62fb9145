/*
 * The C API from C: error codes for bad input, then the golden scans
 * (fixtures/golden, written by `radarloc golden`) pushed row by row must give
 * the host's pose bits. Built and run by scripts/capi.sh:
 *   test_capi BLOB GOLDEN_DIR
 */
#include "radarloc.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CHECK(cond, ...)                                              \
  do {                                                                \
    if (!(cond)) {                                                    \
      fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                   \
      fputc('\n', stderr);                                            \
      exit(1);                                                        \
    }                                                                 \
  } while (0)

static radarloc_context ctx;
static int8_t arena[RADARLOC_MICRO_ARENA_BYTES];
static uint8_t work[RADARLOC_MICRO_WORK_BYTES];
static uint8_t row[RADARLOC_ROW_BYTES];

static uint8_t *read_file(const char *dir, const char *name, size_t *len) {
  char path[4096];
  snprintf(path, sizeof path, "%s%s%s", dir, name[0] ? "/" : "", name);
  FILE *f = fopen(path, "rb");
  CHECK(f != NULL, "cannot open %s", path);
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  uint8_t *data = malloc((size_t)n);
  CHECK(data != NULL && fread(data, 1, (size_t)n, f) == (size_t)n, "cannot read %s", path);
  fclose(f);
  *len = (size_t)n;
  return data;
}

static uint32_t u16_at(const uint8_t *b, size_t at) { return (uint32_t)b[at] | (uint32_t)b[at + 1] << 8; }
static uint32_t u32_at(const uint8_t *b, size_t at) { return u16_at(b, at) | u16_at(b, at + 2) << 16; }

static uint32_t bits(float f) {
  uint32_t u;
  memcpy(&u, &f, sizeof u);
  return u;
}

static radarloc_status init(const uint8_t *blob, size_t len) {
  return radarloc_micro_init(&ctx, blob, len, arena, sizeof arena, work, sizeof work);
}

/* Pushes scan `sc` of scans.bin row by row into `c` (rows cut after the
 * stored bins, zero-padded like a DMA buffer) and checks the pose bits
 * against golden.bin. */
static void run_scan(radarloc_context *c, const uint8_t *scans, const uint8_t *golden, uint32_t sc) {
  uint32_t azimuths = u16_at(scans, 8), stored = u16_at(scans, 12), ops = u16_at(golden, 8);
  size_t cut = 11 + stored;
  radarloc_pose pose;
  radarloc_status s;
  for (uint32_t k = 0; k < azimuths; k++) {
    memset(row, 0, sizeof row);
    memcpy(row, scans + 16 + ((size_t)sc * azimuths + k) * cut, cut);
    s = radarloc_push_row(c, row, sizeof row);
    radarloc_status want = k + 1 == azimuths ? RADARLOC_POSE_READY : RADARLOC_OK;
    CHECK(s == want, "scan %u row %u: %s", sc, k, radarloc_status_name(s));
  }
  CHECK(radarloc_get_pose(c, &pose) == RADARLOC_OK, "pose");
  const float *values[4] = {pose.p_norm, pose.log_q, pose.translation, pose.rotation};
  const int lens[4] = {3, 3, 3, 4};
  size_t w = 16 + (size_t)sc * 4 * (ops + 16) + 4 * (size_t)ops;
  for (int g = 0; g < 4; g++) {
    for (int i = 0; i < lens[g]; i++, w += 4) {
      CHECK(bits(values[g][i]) == u32_at(golden, w), "scan %u: pose word %d: %08x, host %08x", sc, (int)((w - 16) / 4 % (ops + 16) - ops),
            bits(values[g][i]), u32_at(golden, w));
    }
  }
  CHECK(pose.nominal_turn, "scan %u: turn not nominal", sc);
  printf("scan %u: pose bit-identical to the host (p = %.3f %.3f %.3f)\n", sc, pose.translation[0],
         pose.translation[1], pose.translation[2]);
}

int main(int argc, char **argv) {
  CHECK(argc == 3, "usage: %s BLOB GOLDEN_DIR", argv[0]);
  size_t blob_len, scans_len, golden_len;
  uint8_t *blob = read_file(argv[1], "", &blob_len);
  uint8_t *scans = read_file(argv[2], "scans.bin", &scans_len);
  uint8_t *golden = read_file(argv[2], "golden.bin", &golden_len);
  radarloc_pose pose;

  /* Bad input gets its code, and nothing is half-initialised. */
  CHECK(radarloc_push_row(&ctx, row, sizeof row) == RADARLOC_ERROR_NOT_INITIALIZED, "fresh context");
  CHECK(radarloc_get_pose(&ctx, &pose) == RADARLOC_ERROR_NOT_INITIALIZED, "fresh context");
  CHECK(radarloc_micro_init(NULL, blob, blob_len, arena, sizeof arena, work, sizeof work) == RADARLOC_ERROR_NULL, "NULL");
  CHECK(radarloc_micro_init(&ctx, blob, blob_len, arena, sizeof arena - 1, work, sizeof work) ==
            RADARLOC_ERROR_BUFFER_TOO_SMALL, "small arena");
  CHECK(radarloc_micro_init(&ctx, blob, blob_len, arena, sizeof arena, work, sizeof work - 1) ==
            RADARLOC_ERROR_BUFFER_TOO_SMALL, "small work buffer");
  CHECK(init(blob, blob_len - 1) == RADARLOC_ERROR_BLOB_CORRUPT, "truncated blob");
  uint8_t *damaged = malloc(blob_len);
  memcpy(damaged, blob, blob_len);
  damaged[blob_len / 2] ^= 0x10;
  CHECK(init(damaged, blob_len) == RADARLOC_ERROR_BLOB_CORRUPT, "flipped bit");
  CHECK(radarloc_push_row(&ctx, row, sizeof row) == RADARLOC_ERROR_NOT_INITIALIZED, "after failed inits");
  CHECK(strcmp(radarloc_status_name(RADARLOC_ERROR_BLOB_CORRUPT), "RADARLOC_ERROR_BLOB_CORRUPT") == 0, "name");
  /* Any int is a valid argument: values outside the enum are "unknown". */
  CHECK(strcmp(radarloc_status_name(-42), "unknown") == 0, "name of -42");
  CHECK(strcmp(radarloc_status_name(2), "unknown") == 0, "name of 2");
  CHECK(strcmp(radarloc_status_name(1000000), "unknown") == 0, "name of 1e6");
  /* Lengths are checked before any slice is made of them. */
  CHECK(init(blob, SIZE_MAX) == RADARLOC_ERROR_BLOB_CORRUPT, "blob_len SIZE_MAX");

  radarloc_status s = init(blob, blob_len);
  CHECK(s == RADARLOC_OK, "%s", radarloc_status_name(s));
  CHECK(radarloc_get_pose(&ctx, &pose) == RADARLOC_ERROR_NO_POSE, "no turn yet");
  CHECK(radarloc_push_row(&ctx, row, sizeof row - 1) == RADARLOC_ERROR_ROW_LENGTH, "short row");
  CHECK(radarloc_push_row(&ctx, NULL, sizeof row) == RADARLOC_ERROR_NULL, "NULL row");
  CHECK(radarloc_push_row(&ctx, row, SIZE_MAX) == RADARLOC_ERROR_ROW_LENGTH, "row_len SIZE_MAX");
  CHECK(radarloc_get_pose(&ctx, NULL) == RADARLOC_ERROR_NULL, "NULL pose");

  /* The golden scans: rows cut after `stored` bins, zero-padded like a DMA buffer. */
  CHECK(memcmp(scans, "RLSC", 4) == 0 && memcmp(golden, "RLGV", 4) == 0, "vector files");
  uint32_t count = u16_at(scans, 6), azimuths = u16_at(scans, 8), stored = u16_at(scans, 12);
  uint32_t ops = u16_at(golden, 8);
  size_t cut = 11 + stored;
  CHECK(scans_len == 16 + (size_t)count * azimuths * cut, "scans.bin length");
  CHECK(u16_at(golden, 6) == count && golden_len == 16 + (size_t)count * 4 * (ops + 16), "golden.bin length");
  for (uint32_t sc = 0; sc < count; sc++) {
    run_scan(&ctx, scans, golden, sc);
  }
  CHECK(radarloc_reset(&ctx) == RADARLOC_OK, "reset");
  CHECK(radarloc_get_pose(&ctx, &pose) == RADARLOC_ERROR_NO_POSE, "after reset");

  /* radarloc_init: any compiled network, sized by radarloc_required_sizes. */
  size_t need_arena = 0, need_work = 0;
  CHECK(radarloc_required_sizes(damaged, blob_len, &need_arena, &need_work) == RADARLOC_ERROR_BLOB_CORRUPT &&
            need_arena == 0, "sizes of a damaged blob");
  CHECK(radarloc_required_sizes(blob, blob_len, NULL, &need_work) == RADARLOC_ERROR_NULL, "NULL size");
  CHECK(radarloc_required_sizes(blob, blob_len, &need_arena, &need_work) == RADARLOC_OK, "sizes");
  CHECK(need_arena == RADARLOC_MICRO_ARENA_BYTES && need_work == RADARLOC_MICRO_WORK_BYTES, "MICRO sizes %zu %zu",
        need_arena, need_work);
  static radarloc_context ctx2;
  int8_t *arena2 = malloc(need_arena);
  uint8_t *work2 = malloc(need_work);
  CHECK(arena2 != NULL && work2 != NULL, "malloc");
  CHECK(radarloc_init(&ctx2, blob, blob_len, arena2, need_arena - 1, work2, need_work) ==
            RADARLOC_ERROR_BUFFER_TOO_SMALL, "radarloc_init small arena");
  CHECK(radarloc_init(&ctx2, damaged, blob_len, arena2, need_arena, work2, need_work) == RADARLOC_ERROR_BLOB_CORRUPT,
        "radarloc_init damaged");
  s = radarloc_init(&ctx2, blob, blob_len, arena2, need_arena, work2, need_work);
  CHECK(s == RADARLOC_OK, "radarloc_init: %s", radarloc_status_name(s));
  run_scan(&ctx2, scans, golden, count - 1);
  free(arena2);
  free(work2);
  printf("PASS: C API, %u scans (radarloc_micro_init), 1 scan (radarloc_init)\n", count);
  free(damaged);
  free(blob);
  free(scans);
  free(golden);
  return 0;
}
