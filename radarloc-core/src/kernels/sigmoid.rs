//! `LOGISTIC` by the blob's 256-entry table.

use crate::error::Error;

/// Table lookup: `y = table[x + 128]` (the blob's 256-entry sigmoid).
pub fn sigmoid_s8(input: &[i8], table: &[i8], out: &mut [i8]) -> Result<(), Error> {
    let table: &[i8; 256] = table.try_into().map_err(|_| Error::OperandShape)?;
    if input.len() != out.len() {
        return Err(Error::OperandShape);
    }
    // `v as u8 ^ 0x80` is `v + 128`: below 256, so the check folds away.
    let lookup = |v: i8| {
        table
            .get(usize::from((v as u8) ^ 0x80))
            .copied()
            .unwrap_or(0)
    };
    // Four at a time: one loop step per word of output.
    let (quads, tail) = out.as_chunks_mut::<4>();
    let (in_quads, in_tail) = input.as_chunks::<4>();
    for (o, x) in quads.iter_mut().zip(in_quads) {
        // One word load and one XOR make the four indices.
        let w = u32::from_le_bytes(x.map(|b| b as u8)) ^ 0x8080_8080;
        let t = |i: u32| {
            table
                .get(((w >> (8 * i)) & 0xff) as usize)
                .copied()
                .unwrap_or(0)
        };
        *o = [t(0), t(1), t(2), t(3)];
    }
    for (o, &v) in tail.iter_mut().zip(in_tail) {
        *o = lookup(v);
    }
    Ok(())
}
