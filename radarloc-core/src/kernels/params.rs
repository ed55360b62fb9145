//! Kernel parameters: dims, windows, activation range, per-channel
//! quantization read in place from the blob.

/// Channels × height × width of a CHW tensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Dims {
    /// Channels.
    pub c: usize,
    /// Rows.
    pub h: usize,
    /// Columns.
    pub w: usize,
}

impl Dims {
    /// Dims.
    pub const fn new(c: usize, h: usize, w: usize) -> Self {
        Self { c, h, w }
    }

    /// Elements of one channel.
    pub const fn plane(&self) -> usize {
        self.h * self.w
    }

    /// Elements.
    pub const fn elems(&self) -> usize {
        self.c * self.h * self.w
    }
}

/// A square sliding window: kernel size, stride and zero padding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// Kernel size.
    pub k: usize,
    /// Stride (≥ 1).
    pub stride: usize,
    /// Padding on every side.
    pub pad: usize,
}

impl Window {
    /// A window from a graph op's fields.
    pub const fn from_op(k: u8, stride: u8, pad: u8) -> Self {
        Self {
            k: k as usize,
            stride: stride as usize,
            pad: pad as usize,
        }
    }

    /// Output size along one axis for an input of `size` (0 if the window
    /// does not fit or the stride is 0).
    pub const fn out_size(&self, size: usize) -> usize {
        let padded = size + 2 * self.pad;
        if self.stride == 0 || padded < self.k {
            0
        } else {
            (padded - self.k) / self.stride + 1
        }
    }

    /// Input positions `[lo, hi)` covered by output position `o` along an
    /// axis of `size` (padding excluded).
    pub(crate) const fn span(&self, o: usize, size: usize) -> (usize, usize) {
        let start = o * self.stride;
        let lo = start.saturating_sub(self.pad);
        let end = start + self.k;
        let hi = end.saturating_sub(self.pad);
        (lo, if hi < size { hi } else { size })
    }
}

/// The clamp after requantization (TFLite's `activation_min/max`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Activation {
    /// Lowest output (−128, or the output zero point after a ReLU).
    pub min: i32,
    /// Highest output (127).
    pub max: i32,
}

impl Activation {
    /// The range for output zero point `zo`, with or without a fused ReLU.
    pub const fn for_output(zo: i32, relu: bool) -> Self {
        Self {
            min: if relu { zo } else { -128 },
            max: 127,
        }
    }
}

/// The offsets and clamp every requantizing kernel takes (the fields
/// CMSIS-NN's `cmsis_nn_conv_params` / `cmsis_nn_fc_params` share).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OffsetParams {
    /// −(input zero point).
    pub input_offset: i32,
    /// Output zero point.
    pub output_offset: i32,
    /// Clamp after requantization.
    pub activation: Activation,
}

impl OffsetParams {
    /// Offsets for input zero point `zi` and output zero point `zo`, with or
    /// without a fused ReLU.
    pub const fn new(zi: i32, zo: i32, relu: bool) -> Self {
        Self {
            input_offset: -zi,
            output_offset: zo,
            activation: Activation::for_output(zo, relu),
        }
    }

    /// `clamp(MBQM(acc, m, s) + output_offset)`.
    #[inline(always)]
    pub(super) fn requantize(&self, acc: i32, (m, s): (i32, i32)) -> i8 {
        super::requant::requantize(
            acc,
            m,
            s,
            self.output_offset,
            self.activation.min,
            self.activation.max,
        )
    }
}

/// Little-endian `i32` values read in place (no alignment needed).
#[derive(Clone, Copy, Debug, Default)]
pub struct LeI32s<'a>(&'a [u8]);

impl<'a> LeI32s<'a> {
    /// Wraps `bytes` (`None` unless a multiple of 4 long).
    pub const fn new(bytes: &'a [u8]) -> Option<Self> {
        if bytes.len().is_multiple_of(4) {
            Some(Self(bytes))
        } else {
            None
        }
    }

    /// Values.
    pub const fn len(&self) -> usize {
        self.0.len() / 4
    }

    /// Whether there are no values.
    pub const fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Value `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Option<i32> {
        let b = self.0.get(i * 4..i * 4 + 4)?;
        Some(i32::from_le_bytes(b.try_into().ok()?))
    }

    /// All values.
    pub fn iter(&self) -> impl Iterator<Item = i32> + 'a {
        self.0
            .chunks_exact(4)
            .filter_map(|c| <[u8; 4]>::try_from(c).ok())
            .map(i32::from_le_bytes)
    }
}

/// Little-endian `f32` values read in place.
#[derive(Clone, Copy, Debug, Default)]
pub struct LeF32s<'a>(LeI32s<'a>);

impl<'a> LeF32s<'a> {
    /// Wraps `bytes` (`None` unless a multiple of 4 long).
    pub const fn new(bytes: &'a [u8]) -> Option<Self> {
        match LeI32s::new(bytes) {
            Some(v) => Some(Self(v)),
            None => None,
        }
    }

    /// Values.
    pub const fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no values.
    pub const fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Value `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Option<f32> {
        self.0.get(i).map(|v| f32::from_bits(v as u32))
    }
}

/// One Q31 multiplier and shift (CMSIS-NN's
/// `cmsis_nn_per_tensor_quant_params`): the requantization of ops whose
/// every output shares one scale ratio.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PerTensorQuant {
    /// Q31 multiplier.
    pub multiplier: i32,
    /// Shift (positive = left).
    pub shift: i32,
}

impl PerTensorQuant {
    /// (multiplier, shift).
    #[inline(always)]
    pub const fn pair(self) -> (i32, i32) {
        (self.multiplier, self.shift)
    }
}

impl From<(i32, i32)> for PerTensorQuant {
    fn from((multiplier, shift): (i32, i32)) -> Self {
        Self { multiplier, shift }
    }
}

/// Per-channel (or per-stage) Q31 multipliers and shifts.
#[derive(Clone, Copy, Debug, Default)]
pub struct PerChannelQuant<'a> {
    /// Q31 multipliers.
    pub multiplier: LeI32s<'a>,
    /// Shifts (positive = left).
    pub shift: LeI32s<'a>,
}

impl PerChannelQuant<'_> {
    /// (multiplier, shift) of channel `c`.
    #[inline(always)]
    pub fn get(&self, c: usize) -> Option<(i32, i32)> {
        Some((self.multiplier.get(c)?, self.shift.get(c)?))
    }

    /// Channels covered.
    pub fn len(&self) -> usize {
        self.multiplier.len().min(self.shift.len())
    }

    /// Whether no channel is covered.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
