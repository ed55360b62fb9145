//! The shipped files the targets start from, compiled in so that fuzz
//! binaries run from any folder.

/// The shipped MICRO blob (`fixtures/models/micro.rlm`).
pub const MICRO_BLOB: &[u8] = include_bytes!("../../fixtures/models/micro.rlm");
/// A simulated scan PNG (the first fixture traversal's first scan).
pub const SCAN_PNG: &[u8] =
    include_bytes!("../../fixtures/sim/2019-01-10-13-30-44/radar/1547127044000000.png");
/// That traversal's `gps/ins.csv`.
pub const INS_CSV: &[u8] = include_bytes!("../../fixtures/sim/2019-01-10-13-30-44/gps/ins.csv");
/// Its `gps/gps.csv`.
pub const GPS_CSV: &[u8] = include_bytes!("../../fixtures/sim/2019-01-10-13-30-44/gps/gps.csv");
/// Its `gt/radar_odometry.csv`.
pub const ODOMETRY_CSV: &[u8] =
    include_bytes!("../../fixtures/sim/2019-01-10-13-30-44/gt/radar_odometry.csv");
/// Its `radar.timestamps`.
pub const RADAR_TIMESTAMPS: &[u8] =
    include_bytes!("../../fixtures/sim/2019-01-10-13-30-44/radar.timestamps");

use std::sync::OnceLock;

use radarloc_core::ScanGeometry;
use radarloc_host::dataset::oxford::RadarScan;

/// [`SCAN_PNG`] decoded.
pub fn scan() -> &'static RadarScan {
    static SCAN: OnceLock<RadarScan> = OnceLock::new();
    SCAN.get_or_init(|| {
        RadarScan::decode_png(
            SCAN_PNG,
            std::path::Path::new("1547127044000000.png"),
            ScanGeometry::CTS350X,
        )
        .expect("the fixture scan decodes")
    })
}
