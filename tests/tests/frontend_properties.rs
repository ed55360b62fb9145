//! Property tests of the front end over random geometries and grids.

use proptest::prelude::*;
use radarloc_core::polar::{
    polar_to_cartesian, stream_row_buffer_len, LutEntry, PolarLut, PolarScan, StreamingConverter,
};
use radarloc_core::{CartesianGrid, ScanGeometry};
use radarloc_host::dataset::oxford::{RadarScan, RowMeta};
use radarloc_host::frontend::Agreement;
use radarloc_host::reference::cartesian::{polar_to_cartesian_u8, Sampling};

fn geometry() -> impl Strategy<Value = ScanGeometry> {
    (2u16..64, 2u16..200, 0.01f64..2.0, 1u16..8).prop_flat_map(|(azimuths, bins, res, step)| {
        (0..step).prop_map(move |first| ScanGeometry {
            azimuths,
            range_bins: bins,
            range_resolution_m: res,
            encoder_size: azimuths * step,
            first_encoder: first,
            encoder_step: step,
        })
    })
}

fn scan(g: ScanGeometry, seed: u64) -> RadarScan {
    let mut s = seed | 1;
    let meta: Vec<RowMeta> = (0..g.azimuths)
        .map(|k| RowMeta {
            timestamp_us: i64::from(k),
            encoder: g.nominal_encoder(k) as u16,
            valid_flag: 255,
        })
        .collect();
    let power: Vec<u8> = (0..usize::from(g.azimuths) * usize::from(g.range_bins))
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 56) as u8
        })
        .collect();
    RadarScan::from_parts(g, &meta, &power).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn streaming_whole_and_reference_agree(g in geometry(), w in 1u16..80, r in 0.01f64..4.0, crossover: bool, seed: u64) {
        let grid = CartesianGrid::new(w, r);
        let mut storage = vec![LutEntry::ZERO; PolarLut::capacity_for(&grid)];
        let lut = PolarLut::build(g, grid, &mut storage).unwrap();
        let scan = scan(g, seed);
        let mut whole = vec![0; grid.pixels()];
        polar_to_cartesian(&lut, &PolarScan::new_checked(scan.raw(), g).unwrap(), crossover, &mut whole).unwrap();
        let mut rows = vec![0; stream_row_buffer_len(&g)];
        let mut image = vec![0; 2 * grid.pixels()];
        let mut conv = StreamingConverter::new(lut, crossover, &mut rows, &mut image).unwrap();
        for row in scan.rows() {
            conv.push(row).unwrap();
        }
        prop_assert_eq!(conv.image(), &whole[..]);
        let reference = polar_to_cartesian_u8(&scan, &grid, crossover, Sampling::OpenCv);
        let a = Agreement::of(&whole, &reference);
        prop_assert!(a.max_abs_diff <= 1, "max |diff| {}", a.max_abs_diff);
    }
}
