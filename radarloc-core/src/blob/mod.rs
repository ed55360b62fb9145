//! The packed model (`.rlm`): format definitions and CRC.

pub mod crc;
pub mod format;

pub use crc::crc32;
pub use format::{BlobHeader, BufferRecord, DType, Role, ScanRecord, TensorRecord};
