//! Rows from an interrupt while the network runs: the integration a radar
//! next to a Cortex-M4F needs, proven on QEMU mps2-an386.
//!
//! - **The interrupt** (SysTick, standing in for the Ethernet MAC's
//!   DMA-complete interrupt) fires at the radar's row rate: 1 600 rows/s
//!   at 168 MHz, i.e. every 105 000 instructions (under `-icount shift=7`,
//!   336 000 ticks of the 25 MHz CMSDK timer 0 the counts are read from). Its handler copies the next row of
//!   the golden scans into the "DMA buffer" (the copy a DMA engine would
//!   do, not counted) and pushes it into the converter: placed by encoder
//!   angle, converted, never the network.
//! - **The main loop** takes the newest complete turn into the network's
//!   input inside a critical section (one 4 KiB copy; the only time the row
//!   interrupt is masked) and runs the network outside it, while rows keep
//!   arriving into the other image.
//!
//! Plain `cortex-m-rt` with `cortex_m::interrupt::Mutex`: no executor, no
//! scheduler, one handler and a superloop: the shape of most ECU firmware,
//! and the same contract the C API states (`radarloc_ingest_row` from the
//! interrupt, `radarloc_take_turn` masked, `radarloc_run_staged` with
//! interrupts on). RTIC or embassy would give the same split with their
//! own resource locks; neither is needed for one interrupt and one task.
//!
//! After 12 turns (4 800 rows) it checks that every row delivered was
//! pushed, no interrupt was late by a whole period, every turn the network
//! ran gave the golden pose bits of its scan, and every published turn was
//! run or dropped whole (a turn that completes while the network is still
//! busy with an older one replaces the unread one). Prints the figures and
//! `PASS` (scripts/firmware.sh greps them).
#![no_std]
#![no_main]

use core::cell::RefCell;
use core::ptr::addr_of_mut;
use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use cortex_m::interrupt::{self, Mutex};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hprintln};
use radarloc_core::interpreter::{Interpreter, Model};
use radarloc_core::model::{Arena, MICRO_ARENA_BYTES};
use radarloc_core::polar::{builtin, stream_row_buffer_len, StreamingConverter};
use radarloc_core::ScanGeometry;
use radarloc_firmware::fail;
use radarloc_firmware::timer::{instructions, Timer};
use radarloc_firmware::vectors::{Golden, Scans};
use radarloc_firmware::{BLOB, GOLDEN, SCANS};

const GEOMETRY: ScanGeometry = ScanGeometry::CTS350X;
const ROW_BYTES: usize = GEOMETRY.row_bytes();
const PIXELS: usize = 64 * 64;
/// Instructions between rows at 1 600 rows/s on a 168 MHz core.
const ROW_PERIOD_INSTRUCTIONS: u32 = 168_000_000 / 1_600;
/// The same in CMSDK timer ticks (3.2 a instruction under -icount shift=7).
const ROW_PERIOD_TICKS: u32 = ROW_PERIOD_INSTRUCTIONS * 16 / 5;
const TURNS: u32 = 12;
const ROWS_TO_DELIVER: u32 = TURNS * GEOMETRY.azimuths as u32;

static mut ARENA: Arena<MICRO_ARENA_BYTES> = Arena::new();
static mut ROWS: [u8; stream_row_buffer_len(&GEOMETRY)] = [0; stream_row_buffer_len(&GEOMETRY)];
static mut IMAGES: [u8; 2 * PIXELS] = [0; 2 * PIXELS];
/// The row as the radar interface's DMA leaves it (written only by the handler).
static mut DMA_ROW: [u8; ROW_BYTES] = [0; ROW_BYTES];

/// The converter: the handler pushes, the main loop takes.
static CONVERTER: Mutex<RefCell<Option<StreamingConverter<'static, 'static>>>> =
    Mutex::new(RefCell::new(None));
/// Free-running timer 0 (instruction counts), shared read-only.
static CLOCK: Mutex<RefCell<Option<Timer>>> = Mutex::new(RefCell::new(None));

/// Rows the handler delivered.
static DELIVERED: AtomicU32 = AtomicU32::new(0);
/// Rows the converter refused (must stay 0).
static REFUSED: AtomicU32 = AtomicU32::new(0);
/// The handler's worst push, instructions (the DMA copy excluded).
static WORST_PUSH: AtomicU32 = AtomicU32::new(0);
/// Sum of pushes, instructions.
static SUM_PUSH: AtomicU32 = AtomicU32::new(0);
/// Largest gap between two handler entries, ticks.
static WORST_INTERVAL: AtomicU32 = AtomicU32::new(0);
static LAST_ENTRY: AtomicU32 = AtomicU32::new(0);
/// The row after the largest gap.
static WORST_AT: AtomicU32 = AtomicU32::new(0);
static DONE: AtomicBool = AtomicBool::new(false);

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    fail(format_args!("panic: {info}"))
}

/// SysTick ticks per 2^20 ticks of timer 0, measured (SysTick counts the
/// core clock QEMU gives the board; every figure is in timer 0's
/// instruction-calibrated ticks).
fn systick_rate(syst: &mut SYST) -> u64 {
    const PROBE: u32 = 1 << 20;
    const FULL: u32 = 0x00FF_FFFF;
    syst.disable_interrupt();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(FULL);
    syst.clear_current();
    let t0 = now();
    syst.enable_counter();
    while Timer::ticks(t0, now()) < PROBE {}
    let left = SYST::get_current();
    syst.disable_counter();
    u64::from(FULL - left)
}

/// Starts SysTick at the row period (in timer 0's ticks) with its
/// interrupt enabled; returns its reload.
fn start_row_interrupt(syst: &mut SYST) -> u32 {
    let reload = ((u64::from(ROW_PERIOD_TICKS) * systick_rate(syst)) >> 20) as u32;
    syst.set_reload(reload - 1);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
    reload
}

fn now() -> u32 {
    interrupt::free(|cs| CLOCK.borrow(cs).borrow().as_ref().map_or(0, Timer::now))
}

/// The row interrupt: one row of the golden scans (cycled), pushed.
fn on_row(scans: &Scans) {
    let entry = now();
    let last = LAST_ENTRY.swap(entry, Ordering::Relaxed);
    let n = DELIVERED.load(Ordering::Relaxed);
    if n > 0 {
        let gap = Timer::ticks(last, entry);

        if gap > WORST_INTERVAL.fetch_max(gap, Ordering::Relaxed) {
            WORST_AT.store(n, Ordering::Relaxed);
        }
    }
    if n >= ROWS_TO_DELIVER {
        // SAFETY: the handler owns SysTick once main started it.
        unsafe { (*SYST::PTR).csr.modify(|c| c & !0b11) };
        DONE.store(true, Ordering::Release);
        return;
    }
    let azimuths = scans.azimuths;
    let (s, k) = ((n as usize / azimuths) % scans.count, n as usize % azimuths);
    // SAFETY: only this handler touches the DMA buffer, and it does not
    // preempt itself.
    let row = unsafe { &mut *addr_of_mut!(DMA_ROW) };
    if let Some(cut) = scans.row(s, k) {
        if let Some(dst) = row.get_mut(..cut.len()) {
            dst.copy_from_slice(cut);
        }
    }
    let t0 = now();
    let pushed = interrupt::free(|cs| {
        CONVERTER
            .borrow(cs)
            .borrow_mut()
            .as_mut()
            .map(|conv| conv.push_raw(row))
    });
    let cost = instructions(u64::from(Timer::ticks(t0, now()))) as u32;
    if !matches!(pushed, Some(Ok(_))) {
        REFUSED.fetch_add(1, Ordering::Relaxed);
    }
    WORST_PUSH.fetch_max(cost, Ordering::Relaxed);
    SUM_PUSH.fetch_add(cost, Ordering::Relaxed);
    DELIVERED.store(n + 1, Ordering::Relaxed);
}

#[exception]
fn SysTick() {
    if let Ok(scans) = Scans::parse(SCANS) {
        on_row(&scans);
    }
}

#[entry]
fn main() -> ! {
    let scans = Scans::parse(SCANS).unwrap_or_else(|e| fail(format_args!("scans.bin: {e:?}")));
    let golden = Golden::parse(GOLDEN).unwrap_or_else(|e| fail(format_args!("golden.bin: {e:?}")));
    // SAFETY: main runs once; the handler touches none of these (the
    // converter's buffers reach it only through CONVERTER).
    let (arena, rows, images) = unsafe {
        (
            &mut (*addr_of_mut!(ARENA)).0,
            &mut *addr_of_mut!(ROWS),
            &mut *addr_of_mut!(IMAGES),
        )
    };
    let model = Model::micro(BLOB).unwrap_or_else(|e| fail(format_args!("blob: {e:?}")));
    let mut net =
        Interpreter::new(model, arena).unwrap_or_else(|e| fail(format_args!("arena: {e:?}")));
    let conv = StreamingConverter::new(builtin::GRID_64_1_5, true, rows, images)
        .unwrap_or_else(|e| fail(format_args!("converter: {e:?}")));
    interrupt::free(|cs| {
        CONVERTER.borrow(cs).replace(Some(conv));
        CLOCK.borrow(cs).replace(Some(Timer::start()));
    });
    hprintln!(
        "radarloc isr_ingest: rows every {} instructions (1600 rows/s at 168 MHz), {} turns",
        ROW_PERIOD_INSTRUCTIONS,
        TURNS
    );
    let mut core =
        cortex_m::Peripherals::take().unwrap_or_else(|| fail(format_args!("peripherals")));
    let reload = start_row_interrupt(&mut core.SYST);

    let (mut run, mut identical, mut worst_take) = (0u32, 0u32, 0u32);
    let mut run_instructions = 0u64;
    loop {
        // The interrupt is masked from here to the end of the copy: that
        // window is `take`, the latency it adds to a row.
        let (staged, take) = interrupt::free(|cs| {
            let clock = CLOCK.borrow(cs).borrow();
            let t0 = clock.as_ref().map_or(0, Timer::now);
            let staged = CONVERTER
                .borrow(cs)
                .borrow_mut()
                .as_mut()
                .map(|conv| net.stage_turn(conv));
            let t1 = clock.as_ref().map_or(0, Timer::now);
            (staged, instructions(u64::from(Timer::ticks(t0, t1))) as u32)
        });
        match staged {
            Some(Ok(Some(report))) => {
                worst_take = worst_take.max(take);
                let t1 = now();
                let pose = net
                    .run_staged()
                    .unwrap_or_else(|e| fail(format_args!("turn {}: {e:?}", report.sequence)));
                run_instructions += instructions(u64::from(Timer::ticks(t1, now())));
                run += 1;
                // Turn n (from 1) is scan (n − 1) mod count of the cycle.
                let s = (report.sequence as usize - 1) % scans.count;
                let same = pose
                    .bits()
                    .into_iter()
                    .enumerate()
                    .all(|(w, got)| golden.pose_word(s, w) == Some(got));
                if !same || !report.is_nominal() {
                    fail(format_args!(
                        "turn {} (scan {s}): pose differs from the whole-scan path or turn not nominal",
                        report.sequence
                    ));
                }
                identical += 1;
            }
            Some(Ok(None)) => {
                // Nothing to run: poll. (A firmware would sleep in WFI here;
                // under QEMU's -icount sleep=off a sleeping core sees timer
                // 0 run twice as fast as SysTick — measured — so the row
                // rate would be off by two while idle.)
                if DONE.load(Ordering::Acquire) {
                    break;
                }
            }
            Some(Err(e)) => fail(format_args!("stage: {e:?}")),
            None => fail(format_args!("no converter")),
        }
    }
    let counters = interrupt::free(|cs| {
        CONVERTER
            .borrow(cs)
            .borrow()
            .as_ref()
            .map(|c| *c.counters())
    })
    .unwrap_or_else(|| fail(format_args!("no converter")));
    let delivered = DELIVERED.load(Ordering::Relaxed);
    let worst_interval = WORST_INTERVAL.load(Ordering::Relaxed);
    hprintln!(
        "isr systick reload={} for {} timer0 ticks",
        reload,
        ROW_PERIOD_TICKS
    );
    hprintln!(
        "isr rows delivered={} pushed={} refused={} turns published={} run={} dropped={} torn={} bit-identical={}",
        delivered,
        counters.rows,
        REFUSED.load(Ordering::Relaxed),
        counters.turns_published,
        run,
        counters.turns_dropped,
        counters.turns_torn,
        identical
    );
    hprintln!(
        "isr cost row-period={} push-worst={} push-mean={} take-worst={} (interrupts masked) network-mean={} worst-interval-ticks={} at row {} (period {})",
        ROW_PERIOD_INSTRUCTIONS,
        WORST_PUSH.load(Ordering::Relaxed),
        SUM_PUSH.load(Ordering::Relaxed) / delivered.max(1),
        worst_take,
        run_instructions / u64::from(run.max(1)),
        worst_interval,
        WORST_AT.load(Ordering::Relaxed),
        ROW_PERIOD_TICKS
    );
    let every_row = delivered == ROWS_TO_DELIVER && counters.rows == delivered;
    let on_time = worst_interval < ROW_PERIOD_TICKS + ROW_PERIOD_TICKS / 2;
    let accounted = counters.turns_published == run + counters.turns_dropped;
    if !(every_row && on_time && accounted && counters.turns_torn == 0 && run >= 1) {
        fail(format_args!(
            "rows taken {every_row}, on time {on_time}, turns accounted {accounted}: {counters:?}"
        ));
    }
    hprintln!("PASS");
    debug::exit(debug::EXIT_SUCCESS);
    radarloc_firmware::halt()
}
