//! The packed model (`.rlm`): format definitions, CRC, the integrity
//! reader beside its writer, and the tensor table.

pub mod crc;
pub mod format;
mod reader;
mod tensors;
pub mod writer;

pub use crc::{crc32, Crc32};
pub use format::{
    BlobHeader, BufferRecord, DType, Role, ScanRecord, TensorRecord, MAX_DEQUANT, MAX_FIX_SIGMA,
    MAX_TRANSLATION_MEAN_M, MAX_TRANSLATION_STD_M, MIN_FIX_SIGMA, MIN_TRANSLATION_STD_M,
};
pub use reader::Blob;
pub use tensors::{OpTensors, TensorCursor};
pub use writer::{buffer_len, emit};
