//! The golden vectors' readers: the format's one definition, the no_std
//! crate `radarloc-golden`, which the host writes them with.

pub use radarloc_golden::{Golden, Scans, VectorError, HEADER_BYTES, POSE_WORDS, ROW_META};
