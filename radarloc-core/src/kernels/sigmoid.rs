//! `LOGISTIC` by the blob's 256-entry table.

use crate::error::Error;

/// Table lookup: `y = table[x + 128]` (the blob's 256-entry sigmoid).
pub fn sigmoid_s8(input: &[i8], table: &[i8], out: &mut [i8]) -> Result<(), Error> {
    let table: &[i8; 256] = table.try_into().map_err(|_| Error::OperandShape)?;
    if input.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for (o, &v) in out.iter_mut().zip(input) {
        *o = table
            .get(usize::from((v as u8) ^ 0x80))
            .copied()
            .unwrap_or(0);
    }
    Ok(())
}
