/*
 * C firmware on an emulated Cortex-M4F (QEMU mps2-an386): the C API's
 * interrupt/task split as an integrator writes it.
 *
 * - SysTick fires at the radar's row rate (1 600 rows/s on a 168 MHz core:
 *   every 105 000 instructions, 336 000 ticks of the 25 MHz clock under
 *   -icount shift=7); its handler copies the next golden row into the DMA
 *   buffer and calls radarloc_ingest_row: never the network.
 * - main masks the interrupt around radarloc_take_turn (one image copy),
 *   then runs radarloc_run_staged with interrupts on.
 *
 * Every turn run must give the host's pose bits (fixtures/golden, read
 * over semihosting with newlib's stdio); every row delivered must be
 * ingested. Exit status 0 on pass (scripts/firmware.sh).
 */
#include "radarloc.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TURNS 10u /* unsigned int: printed with %u */
#define SYSTICK_RELOAD 336000u

static radarloc_context ctx;
static int8_t arena[RADARLOC_MICRO_ARENA_BYTES] __attribute__((aligned(8)));
static uint8_t work[RADARLOC_MICRO_WORK_BYTES];
static uint8_t dma_row[RADARLOC_ROW_BYTES];

static const uint8_t *scans;
static uint32_t count, azimuths, cut;
static volatile uint32_t delivered, refused, turns_ready;
static volatile int done;

static uint32_t u16_at(const uint8_t *b, size_t at) { return (uint32_t)b[at] | (uint32_t)b[at + 1] << 8; }
static uint32_t u32_at(const uint8_t *b, size_t at) { return u16_at(b, at) | u16_at(b, at + 2) << 16; }

static uint8_t *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (f == NULL) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  uint8_t *data = malloc((size_t)n);
  if (data == NULL || fread(data, 1, (size_t)n, f) != (size_t)n) return NULL;
  fclose(f);
  *len = (size_t)n;
  return data;
}

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

/* The row interrupt: the DMA's copy, then the library's ingest. */
void systick_handler(void) {
  uint32_t n = delivered;
  if (n >= TURNS * azimuths) {
    SYST_CSR = 0;
    done = 1;
    return;
  }
  uint32_t sc = (n / azimuths) % count, k = n % azimuths;
  memset(dma_row, 0, sizeof dma_row);
  memcpy(dma_row, scans + 16 + ((size_t)sc * azimuths + k) * cut, cut);
  radarloc_status s = radarloc_ingest_row(&ctx, dma_row, sizeof dma_row);
  if (s == RADARLOC_TURN_READY) turns_ready++;
  else if (s != RADARLOC_OK) refused++;
  delivered = n + 1;
}

static uint32_t bits(float f) {
  uint32_t u;
  memcpy(&u, &f, sizeof u);
  return u;
}

int main(void) {
  size_t blob_len, scans_len, golden_len;
  const uint8_t *blob = read_file("fixtures/models/micro.rlm", &blob_len);
  scans = read_file("fixtures/golden/scans.bin", &scans_len);
  const uint8_t *golden = read_file("fixtures/golden/golden.bin", &golden_len);
  if (blob == NULL || scans == NULL || golden == NULL) {
    printf("FAIL cannot read the fixtures\n");
    exit(1);
  }
  count = u16_at(scans, 6);
  azimuths = u16_at(scans, 8);
  cut = 11 + u16_at(scans, 12);
  uint32_t ops = u16_at(golden, 8);
  radarloc_status s = radarloc_micro_init(&ctx, blob, blob_len, arena, sizeof arena, work, sizeof work);
  if (s != RADARLOC_OK) {
    printf("FAIL init: %s\n", radarloc_status_name(s));
    exit(1);
  }
  printf("radarloc C firmware: rows every %u SysTick ticks, %u turns\n", SYSTICK_RELOAD, TURNS);
  SYST_RVR = SYSTICK_RELOAD - 1;
  SYST_CVR = 0;
  SYST_CSR = 0x7; /* processor clock, interrupt, enable */

  uint32_t run = 0, identical = 0;
  for (;;) {
    __asm volatile("cpsid i" ::: "memory");
    s = radarloc_take_turn(&ctx);
    __asm volatile("cpsie i" ::: "memory");
    if (s == RADARLOC_NO_TURN) {
      if (done) break;
      continue; /* poll: see examples/isr_ingest.rs on WFI under -icount */
    }
    if (s != RADARLOC_OK) {
      printf("FAIL take: %s\n", radarloc_status_name(s));
      exit(1);
    }
    radarloc_pose pose;
    s = radarloc_run_staged(&ctx, &pose);
    if (s != RADARLOC_OK) {
      printf("FAIL run: %s\n", radarloc_status_name(s));
      exit(1);
    }
    run++;
    uint32_t sc = (pose.turn_sequence - 1) % count;
    const float *values[4] = {pose.p_norm, pose.log_q, pose.translation, pose.rotation};
    const int lens[4] = {3, 3, 3, 4};
    size_t w = 16 + (size_t)sc * 4 * (ops + 16) + 4 * (size_t)ops;
    int same = pose.nominal_turn;
    for (int g = 0; g < 4; g++)
      for (int i = 0; i < lens[g]; i++, w += 4) same &= bits(values[g][i]) == u32_at(golden, w);
    if (!same) {
      printf("FAIL turn %" PRIu32 " (scan %" PRIu32 "): pose differs from the host's\n", pose.turn_sequence, sc);
      exit(1);
    }
    identical++;
  }
  radarloc_ingest_stats st;
  radarloc_get_ingest_stats(&ctx, &st);
  printf("c-firmware rows delivered=%" PRIu32 " ingested=%" PRIu32 " refused=%" PRIu32 " turns published=%" PRIu32
         " run=%" PRIu32 " dropped=%" PRIu32 " torn=%" PRIu32 " bit-identical=%" PRIu32 "\n",
         delivered, st.rows, refused, st.turns_published, run, st.turns_dropped, st.turns_torn, identical);
  if (delivered != TURNS * azimuths || st.rows != delivered || refused != 0 || st.turns_torn != 0 || run == 0 ||
      st.turns_published != run + st.turns_dropped) {
    printf("FAIL rows or turns unaccounted for\n");
    exit(1);
  }
  printf("PASS\n");
  exit(0);
}
