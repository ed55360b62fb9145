//! Rows placed by encoder angle: lost, duplicated, reordered, jittered and
//! burst-lost rows, pushed through the streaming converter over several
//! turns, against the whole-scan converter on the scan repaired by the
//! documented fill rule (a missing slot holds the last row before it in its
//! turn, or the first row of the turn when none is before it; a run of more
//! than `MAX_FILL` missing slots drops the turn).

use proptest::prelude::*;
use radarloc_core::polar::{
    builtin, polar_to_cartesian, stream_image_buffer_len, stream_row_buffer_len, PolarLut,
    PolarScan, Progress, StreamingConverter, MAX_FILL,
};
use radarloc_core::ScanGeometry;

/// What happens to one row on its way.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fate {
    Clean,
    Lost,
    Duplicated,
    /// Arrives after the next row (reordered).
    SwappedWithNext,
    /// Encoder angle off by this many counts (|j| ≤ 6 of a step of 14).
    Jitter(i8),
    /// An extra packet with an angle halfway between slots, before the row.
    StrayBefore,
}

fn fate() -> impl Strategy<Value = Fate> {
    prop_oneof![
        60 => Just(Fate::Clean),
        6 => Just(Fate::Lost),
        3 => Just(Fate::Duplicated),
        3 => Just(Fate::SwappedWithNext),
        4 => (1i8..=6).prop_flat_map(|j| prop_oneof![Just(Fate::Jitter(j)), Just(Fate::Jitter(-j))]),
        2 => Just(Fate::StrayBefore),
    ]
}

/// A turn's fates: random per row, then maybe one burst of losses.
fn turn(n: usize) -> impl Strategy<Value = Vec<Fate>> {
    (
        proptest::collection::vec(fate(), n),
        proptest::option::of((0..n, 1usize..12)),
    )
        .prop_map(move |(mut fates, burst)| {
            if let Some((at, len)) = burst {
                for f in fates.iter_mut().skip(at).take(len) {
                    *f = Fate::Lost;
                }
            }
            // A swap needs a clean successor in the same turn.
            for k in 0..n {
                if fates[k] == Fate::SwappedWithNext && (k + 1 == n || fates[k + 1] != Fate::Clean)
                {
                    fates[k] = Fate::Clean;
                }
            }
            fates
        })
}

/// Power of turn `t`, slot `k` (distinct per turn and slot).
fn power(g: &ScanGeometry, t: usize, k: usize) -> Vec<u8> {
    let mut s = (t as u64 * 1000 + k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..g.range_bins)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 56) as u8
        })
        .collect()
}

fn raw_row(g: &ScanGeometry, ts: i64, encoder: u16, power: &[u8]) -> Vec<u8> {
    let mut raw = Vec::with_capacity(g.row_bytes());
    raw.extend_from_slice(&ts.to_le_bytes());
    raw.extend_from_slice(&encoder.to_le_bytes());
    raw.push(255);
    raw.extend_from_slice(power);
    raw
}

/// The packets the radar's turns become, in arrival order.
fn deliver(g: &ScanGeometry, turns: &[Vec<Fate>]) -> Vec<Vec<u8>> {
    let n = usize::from(g.azimuths);
    let mut out = Vec::new();
    for (t, fates) in turns.iter().enumerate() {
        let mut held: Option<Vec<u8>> = None;
        for (k, fate) in fates.iter().enumerate() {
            let ts = 1_000_000 + ((t * n + k) as i64) * 625;
            let nominal = g.nominal_encoder(k as u16) as i32;
            let row = |enc: i32| {
                raw_row(
                    g,
                    ts,
                    enc.rem_euclid(i32::from(g.encoder_size)) as u16,
                    &power(g, t, k),
                )
            };
            match *fate {
                Fate::Clean => out.push(row(nominal)),
                Fate::Lost => {}
                Fate::Duplicated => {
                    out.push(row(nominal));
                    out.push(row(nominal));
                }
                Fate::SwappedWithNext => held = Some(row(nominal)),
                Fate::Jitter(j) => out.push(row(nominal + i32::from(j))),
                Fate::StrayBefore => {
                    out.push(raw_row(g, ts, (nominal + 7) as u16, &power(g, t, k)));
                    out.push(row(nominal));
                }
            }
            if *fate != Fate::SwappedWithNext {
                if let Some(late) = held.take() {
                    out.push(late);
                }
            }
        }
    }
    out
}

/// A turn as the fill rule repairs it: the rows the converter keeps (a
/// swapped row arrives late and is dropped, so its slot is missing), or
/// `None` if a run of missing slots longer than `MAX_FILL` drops it.
fn repaired(g: &ScanGeometry, t: usize, fates: &[Fate]) -> Option<Vec<u8>> {
    let present: Vec<bool> = fates
        .iter()
        .map(|f| !matches!(f, Fate::Lost | Fate::SwappedWithNext))
        .collect();
    let mut run = 0;
    for &p in &present {
        run = if p { 0 } else { run + 1 };
        if run > usize::from(MAX_FILL) {
            return None;
        }
    }
    let first = present.iter().position(|&p| p)?;
    let mut scan = Vec::with_capacity(g.scan_bytes());
    let mut source = first;
    for (k, fate) in fates.iter().enumerate() {
        if present[k] {
            source = k;
        }
        let enc = match *fate {
            Fate::Jitter(j) if present[k] => g.nominal_encoder(k as u16) as i32 + i32::from(j),
            _ => g.nominal_encoder(k as u16) as i32,
        };
        let src = if k < first { first } else { source };
        scan.extend(raw_row(
            g,
            0,
            enc.rem_euclid(5600) as u16,
            &power(g, t, src),
        ));
    }
    Some(scan)
}

fn whole(lut: &PolarLut<'_>, scan: &[u8]) -> Vec<u8> {
    let scan = PolarScan::new_checked(scan, *lut.geometry()).unwrap();
    let mut out = vec![0; lut.grid().pixels()];
    polar_to_cartesian(lut, &scan, true, &mut out).unwrap();
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Every turn is published exactly when its losses are repairable, equal
    /// bit for bit to the whole-scan image of its repaired scan, with every
    /// fault reported in its own turn only.
    #[test]
    fn faulty_streams_equal_their_repaired_scans(
        turns in proptest::collection::vec(turn(400), 3),
    ) {
        let g = ScanGeometry::CTS350X;
        let lut = builtin::GRID_64_1_5;
        let mut rows = vec![0; stream_row_buffer_len(&g)];
        let mut images = vec![0; stream_image_buffer_len(lut.grid())];
        let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut images).unwrap();
        let mut packets = deliver(&g, &turns);
        // The first row of a fourth turn ends the third if its tail was lost.
        packets.push(raw_row(&g, 9_000_000, 13, &power(&g, 3, 0)));
        let mut published = Vec::new();
        let mut input = vec![0; lut.grid().pixels()];
        for p in &packets {
            if conv.push_raw(p).unwrap() == Progress::Complete {
                let report = conv.take_turn(&mut input).unwrap().unwrap();
                published.push((input.clone(), report));
            }
        }
        let expected: Vec<(usize, Vec<u8>)> = turns
            .iter()
            .enumerate()
            .filter_map(|(t, f)| repaired(&g, t, f).map(|s| (t, whole(&lut, &s))))
            .collect();
        prop_assert_eq!(published.len(), expected.len());
        let c = *conv.counters();
        prop_assert_eq!(c.turns_torn as usize, 3 - expected.len());
        prop_assert_eq!(c.turns_dropped, 0);
        let all_dropped = turns
            .iter()
            .flatten()
            .filter(|f| matches!(f, Fate::Duplicated | Fate::SwappedWithNext))
            .count();
        prop_assert_eq!(c.rows_dropped as usize, all_dropped);
        prop_assert_eq!(c.rows as usize, packets.len());
        for ((image, report), (t, want)) in published.iter().zip(&expected) {
            prop_assert!(image == want, "turn {} differs from its repaired scan", t);
            let fates = &turns[*t];
            let missing: Vec<u16> = (0..400u16)
                .filter(|&k| matches!(fates[usize::from(k)], Fate::Lost | Fate::SwappedWithNext))
                .collect();
            prop_assert_eq!(report.filled.iter().collect::<Vec<_>>(), missing.clone());
            // A copy of the last row, or row 398 arriving after 399, comes
            // after its turn was published: counted in the counters only.
            let dropped = fates
                .iter()
                .enumerate()
                .filter(|(k, f)| match f {
                    Fate::Duplicated => *k != 399,
                    Fate::SwappedWithNext => *k != 398,
                    _ => false,
                })
                .count();
            prop_assert_eq!(usize::from(report.dropped), dropped);
            // A stray angle counts in the turn of the row after it.
            let strays = fates.iter().filter(|f| **f == Fate::StrayBefore).count();
            prop_assert_eq!(usize::from(report.unmatched), strays);
            let jittered: Vec<u16> = (0..400u16)
                .filter(|&k| matches!(fates[usize::from(k)], Fate::Jitter(_)))
                .collect();
            prop_assert_eq!(report.encoder_mismatch.iter().collect::<Vec<_>>(), jittered);
            prop_assert_eq!(report.is_nominal(), missing.is_empty() && dropped == 0 && strays == 0 && report.encoder_mismatch.is_empty());
        }
    }
}

/// A clean turn after any fault is bit-identical to the clean whole scan:
/// no fault reaches past its own turn.
#[test]
fn a_fault_never_reaches_the_next_turn() {
    let g = ScanGeometry::CTS350X;
    let lut = builtin::GRID_64_1_5;
    let clean = vec![Fate::Clean; 400];
    let want = whole(&lut, &repaired(&g, 1, &clean).unwrap());
    let mut faults: Vec<Vec<Fate>> = Vec::new();
    for (at, len) in [
        (0, 1),
        (0, 5),
        (0, 40),
        (397, 3),
        (395, 5),
        (200, 300),
        (10, 390),
    ] {
        let mut f = clean.clone();
        for x in f.iter_mut().skip(at).take(len) {
            *x = Fate::Lost;
        }
        faults.push(f);
    }
    let mut dup = clean.clone();
    dup[399] = Fate::Duplicated;
    faults.push(dup);
    for f in faults {
        let mut rows = vec![0; stream_row_buffer_len(&g)];
        let mut images = vec![0; stream_image_buffer_len(lut.grid())];
        let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut images).unwrap();
        let mut input = vec![0; lut.grid().pixels()];
        let mut last = None;
        for p in deliver(&g, &[f.clone(), clean.clone()]) {
            if conv.push_raw(&p).unwrap() == Progress::Complete {
                last = conv.take_turn(&mut input).unwrap();
            }
        }
        let report = last.expect("the clean turn is published");
        assert!(report.is_nominal(), "{report:?}");
        assert_eq!(input, want, "the clean turn after {f:?}");
    }
}

/// A task that falls behind loses the older turn, counted, and never reads
/// a torn image: what it takes is always one whole turn.
#[test]
fn an_unread_turn_is_overwritten_whole_and_counted() {
    let g = ScanGeometry::CTS350X;
    let lut = builtin::GRID_64_1_5;
    let clean = vec![Fate::Clean; 400];
    let mut rows = vec![0; stream_row_buffer_len(&g)];
    let mut images = vec![0; stream_image_buffer_len(lut.grid())];
    let mut conv = StreamingConverter::new(lut, true, &mut rows, &mut images).unwrap();
    let turns = vec![clean.clone(), clean.clone(), clean.clone()];
    let packets = deliver(&g, &turns);
    let mut input = vec![0; lut.grid().pixels()];
    for (i, p) in packets.iter().enumerate() {
        conv.push_raw(p).unwrap();
        // The task takes nothing during the first two turns, then, in the
        // middle of the third, the newest complete one.
        if i == 400 * 2 + 200 {
            let report = conv.take_turn(&mut input).unwrap().unwrap();
            assert_eq!(report.sequence, 2);
            assert_eq!(input, whole(&lut, &repaired(&g, 1, &clean).unwrap()));
        }
    }
    let c = *conv.counters();
    assert_eq!(
        (c.turns_published, c.turns_dropped, c.turns_taken),
        (3, 1, 1)
    );
    assert!(conv.take_turn(&mut input).unwrap().is_some());
    assert_eq!(input, whole(&lut, &repaired(&g, 2, &clean).unwrap()));
    assert!(conv.take_turn(&mut input).unwrap().is_none());
    assert_eq!(conv.counters().rows, 1200);
}
