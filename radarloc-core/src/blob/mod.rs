//! The packed model (`.rlm`): format definitions, CRC, the integrity
//! reader and the tensor table.

pub mod crc;
pub mod format;
mod reader;
mod tensors;

pub use crc::{crc32, Crc32};
pub use format::{BlobHeader, BufferRecord, DType, Role, ScanRecord, TensorRecord};
pub use reader::Blob;
pub use tensors::{OpTensors, TensorCursor};
