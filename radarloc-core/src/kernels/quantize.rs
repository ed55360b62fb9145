//! `QUANTIZE` of the u8 image: the network's first op.

use crate::error::Error;

/// u8 image → int8 input tensor: `q = pixel − 128` (scale 1/255).
pub fn quantize_u8(image: &[u8], out: &mut [i8]) -> Result<(), Error> {
    if image.len() != out.len() {
        return Err(Error::OperandShape);
    }
    for (o, &p) in out.iter_mut().zip(image) {
        *o = (p ^ 0x80) as i8;
    }
    Ok(())
}
