//! int8 kernels (ARCHITECTURE.md §4, `docs/blob-format.md` "Arithmetic").
//!
//! Named and parameterised as TFLite Micro / CMSIS-NN name them:
//! `input_offset` is −(input zero point), `output_offset` the output zero
//! point, `activation_min/max` the clamp (a fused ReLU raises the minimum to
//! the output zero point). Tensors are CHW `i8` slices owned by the caller;
//! per-channel int32 parameters are read in place from the blob
//! ([`LeI32s`]). Every kernel checks its operands' lengths against the dims
//! it is given before touching them and returns [`Error::OperandShape`]
//! otherwise.
//!
//! Accumulators wrap modulo 2³² (as the SMLAD-based kernels of CMSIS-NN
//! do); because wrapping addition is associative and commutative, any
//! summation order gives the same bits, so kernels are free to reorder
//! their loops and stay bit-exact with the integer reference.
//!
//! One parameter convention (CMSIS-NN's): every requantizing kernel takes
//! its operands' [`Dims`], an [`OffsetParams`] (offsets and clamp) and
//! either a [`PerChannelQuant`] (conv, FC, affine, the three stages of
//! add) or a [`PerTensorQuant`] (upsample, mean, mul). One family per
//! file: `quantize`, `conv/`, `affine`, `pool`, `upsample`, `mean`,
//! `sigmoid`, `elementwise` (mul, add), `fully_connected`.
//!
//! [`Error::OperandShape`]: crate::Error::OperandShape

mod affine;
mod conv;
#[cfg(all(feature = "dsp", target_arch = "arm"))]
mod dsp;
mod elementwise;
mod fully_connected;
mod mean;
mod params;
mod pool;
mod quantize;
mod requant;
mod sigmoid;
mod upsample;

pub use affine::affine_s8;
pub use conv::{convolve_s8, ConvInput};
pub use elementwise::{elementwise_add_s8, elementwise_mul_s8};
pub use fully_connected::{fully_connected_f32_out, fully_connected_s8};
pub use mean::mean_s8;
pub use params::{
    Activation, Dims, LeF32s, LeI32s, OffsetParams, PerChannelQuant, PerTensorQuant, Window,
};
pub use pool::{avgpool_s8, global_avgpool_s8, max_pool_s8};
pub use quantize::quantize_u8;
pub use requant::{
    multiply_by_quantized_multiplier, rounded_mean, rounding_divide_by_pot,
    saturating_rounding_doubling_high_mul,
};
pub use sigmoid::sigmoid_s8;
pub use upsample::upsample2x_s8;

#[cfg(test)]
mod tests;
