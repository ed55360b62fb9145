//! Generates the built-in polar→Cartesian lookup tables (`polar::builtin`)
//! with the very code the crate uses to build tables at run time.

#[allow(dead_code)]
#[path = "src/error.rs"]
mod error;
#[allow(dead_code)]
#[path = "src/geometry.rs"]
mod geometry;
#[allow(dead_code)]
#[path = "src/polar/lut/mod.rs"]
mod lut;
// `lut/` refers to `super::sdk`.
#[allow(dead_code)]
#[path = "src/polar/sdk.rs"]
mod sdk;

use std::fmt::Write as _;

use geometry::{CartesianGrid, ScanGeometry};
use lut::{LutEntry, PolarLut};

/// (name, width, resolution) of every built-in table.
const GRIDS: &[(&str, u16, f64)] = &[
    ("OXFORD_512_0_25", 512, 0.25),
    ("GRID_256_0_5", 256, 0.5),
    ("GRID_224_0_5", 224, 0.5),
    ("GRID_128_1_0", 128, 1.0),
    ("GRID_64_1_5", 64, 1.5),
];

fn main() {
    for f in [
        "build.rs",
        "src/error.rs",
        "src/geometry.rs",
        "src/polar/lut/mod.rs",
        "src/polar/lut/generate.rs",
        "src/polar/sdk.rs",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
    let geometry = ScanGeometry::CTS350X;
    let mut src = String::new();
    for &(name, width, resolution) in GRIDS {
        let grid = CartesianGrid::new(width, resolution);
        let mut storage = vec![LutEntry::ZERO; PolarLut::capacity_for(&grid)];
        let lut = match PolarLut::build(geometry, grid, &mut storage) {
            Ok(lut) => lut,
            Err(e) => panic!("cannot build lookup table {name}: {e}"),
        };
        let o = lut.offsets();
        let _ = writeln!(src, "/// Entries of [`{name}`].");
        let _ = writeln!(src, "static {name}_ENTRIES: [LutEntry; {}] = [", lut.len());
        for e in lut.entries() {
            let _ = writeln!(src, "LutEntry([{:#x}, {:#x}]),", e.0[0], e.0[1]);
        }
        let _ = writeln!(src, "];");
        let _ = writeln!(src, "/// Exceptions of [`{name}`] (two words pairs each).");
        let _ = writeln!(
            src,
            "static {name}_EXCEPTIONS: [LutEntry; {}] = [",
            lut.exception_words().len()
        );
        for e in lut.exception_words() {
            let _ = writeln!(src, "LutEntry([{:#x}, {:#x}]),", e.0[0], e.0[1]);
        }
        let _ = writeln!(src, "];");
        let _ = writeln!(
            src,
            "/// Built-in table: {width} px × {resolution} m, CTS350-X geometry ({} entries, {} exceptions).",
            lut.len(),
            lut.exception_count()
        );
        let _ = writeln!(
            src,
            "pub static {name}: PolarLut<'static> = PolarLut::from_generated(\
             ScanGeometry::CTS350X, CartesianGrid::new({width}, f64::from_bits({:#x})), \
             ImageOffsets {{ base_q5: {:?}, fix_step: {:?} }}, &{name}_ENTRIES, &{name}_EXCEPTIONS);",
            resolution.to_bits(),
            o.base_q5,
            o.fix_step
        );
        let _ = writeln!(src, "/// Flash bytes of [`{name}`]'s entries.");
        let _ = writeln!(src, "pub const {name}_BYTES: usize = {};", lut.bytes());
    }
    let names: Vec<String> = GRIDS
        .iter()
        .map(|&(name, _, _)| format!("&{name}"))
        .collect();
    let _ = writeln!(
        src,
        "/// Every built-in table (using it links them all: {} bytes of entries).",
        GRIDS
            .iter()
            .map(|&(name, _, _)| format!("{name}_BYTES"))
            .collect::<Vec<_>>()
            .join(" + ")
    );
    let _ = writeln!(
        src,
        "pub static ALL: [&PolarLut<'static>; {}] = [{}];",
        GRIDS.len(),
        names.join(", ")
    );
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR set by cargo"));
    std::fs::write(out.join("builtin_luts.rs"), src).expect("write builtin_luts.rs");
}
