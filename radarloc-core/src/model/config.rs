//! The network architecture as a compile-time configuration.
//!
//! A [`ModelConfig`] is plain `const` data; everything else (the layer
//! graph, buffer sizes, the arena) is derived from it by `const fn`s, so a
//! firmware build sizes its memory for exactly the network it runs. The
//! presets are [`PAPER`] (the paper's network) and [`MICRO`] (sized for a
//! Cortex-M7-class MCU); the ablations of the paper's Table II are other
//! values of the same type.

use crate::geometry::CartesianGrid;

/// Most attention levels a configuration may have.
pub const MAX_LEVELS: usize = 8;

/// The self-attention module in front of the encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Attention {
    /// No attention: the image goes straight into the encoder ("w/o SA").
    None,
    /// Plain U-Net of `widths.len()` levels ("SA w/ UNet"): encoder nodes
    /// X^{i,0} and decoder nodes X^{i,n−1−i}; the mask comes from X^{0,n−1}.
    UNet {
        /// Channels of the nodes at each level, top level first.
        widths: &'static [u16],
    },
    /// UNet++ nested encoder–decoder of `widths.len()` levels: nodes X^{i,j}
    /// for i + j < n, X^{i,j} = g([X^{i,0..j−1}, up(X^{i+1,j−1})]); the mask
    /// comes from the mean of X^{0,0..n−1}.
    UNetPlusPlus {
        /// Channels of the nodes at each level, top level first.
        widths: &'static [u16],
    },
}

/// A DenseNet encoder (pre-activation BN-ReLU-conv layers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseNetConfig {
    /// Output channels of the stem convolution.
    pub stem_channels: u16,
    /// Stem kernel size (square), padding `kernel / 2`.
    pub stem_kernel: u8,
    /// Stem stride.
    pub stem_stride: u8,
    /// Whether a 3×3/2 max-pool (padding 1) follows the stem.
    pub stem_pool: bool,
    /// Layers per dense block.
    pub blocks: &'static [u8],
    /// Channels each dense layer adds.
    pub growth: u16,
    /// Width of the 1×1 bottleneck in front of each 3×3 (0: no bottleneck).
    pub bottleneck: u16,
    /// Transition compression in percent (50 = halve the channels).
    pub compression_percent: u8,
}

/// A ResNet encoder of basic blocks (the paper's "ResNet" ablation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResNetConfig {
    /// Output channels of the stem convolution.
    pub stem_channels: u16,
    /// Stem kernel size, padding `kernel / 2`.
    pub stem_kernel: u8,
    /// Stem stride.
    pub stem_stride: u8,
    /// Whether a 3×3/2 max-pool (padding 1) follows the stem.
    pub stem_pool: bool,
    /// Basic blocks per stage; every stage after the first halves the resolution.
    pub stages: &'static [u8],
    /// Channels per stage (same length as `stages`).
    pub widths: &'static [u16],
}

/// The encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Encoder {
    /// DenseNet.
    DenseNet(DenseNetConfig),
    /// ResNet.
    ResNet(ResNetConfig),
}

/// A complete RadarLoc network.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelConfig {
    /// Short name, e.g. `"MICRO"`.
    pub name: &'static str,
    /// The Cartesian input image (grey, one channel).
    pub input: CartesianGrid,
    /// Self-attention module.
    pub attention: Attention,
    /// Encoder.
    pub encoder: Encoder,
    /// Width M of the fully connected layer after global average pooling
    /// (followed by ReLU).
    pub features: u16,
    /// Hidden widths of each of the two head MLPs (translation, rotation);
    /// ReLU between layers, none after the last (which has 3 outputs).
    pub head_hidden: &'static [u16],
}

/// The paper's network: 224×224 input, UNet++ attention of 6 levels
/// (8…256 channels), DenseNet-121, M = 2048, linear heads (AtLoc-style).
pub const PAPER: ModelConfig = ModelConfig {
    name: "PAPER",
    input: CartesianGrid::new(224, 0.5),
    attention: Attention::UNetPlusPlus {
        widths: &[8, 16, 32, 64, 128, 256],
    },
    encoder: Encoder::DenseNet(DenseNetConfig {
        stem_channels: 64,
        stem_kernel: 7,
        stem_stride: 2,
        stem_pool: true,
        blocks: &[6, 12, 24, 16],
        growth: 32,
        bottleneck: 128,
        compression_percent: 50,
    }),
    features: 2048,
    head_hidden: &[],
};

/// The MCU-sized network: 64×64 input at 1.5 m/px (±48 m around the car),
/// UNet++ attention of 3 levels (4/8/16 channels), a DenseNet of blocks
/// [4, 8, 8] with growth 12 and a 48-wide bottleneck, M = 128, heads with
/// one hidden layer of 32. See ARCHITECTURE.md for the budget.
pub const MICRO: ModelConfig = ModelConfig {
    name: "MICRO",
    input: CartesianGrid::new(64, 1.5),
    attention: Attention::UNetPlusPlus {
        widths: &[4, 8, 16],
    },
    encoder: Encoder::DenseNet(DenseNetConfig {
        stem_channels: 16,
        stem_kernel: 7,
        stem_stride: 2,
        stem_pool: true,
        blocks: &[4, 8, 8],
        growth: 12,
        bottleneck: 48,
        compression_percent: 50,
    }),
    features: 128,
    head_hidden: &[32],
};

/// MICRO with plain U-Net attention (the paper's "SA w/ UNet" ablation).
pub const MICRO_UNET: ModelConfig = ModelConfig {
    name: "MICRO-UNET",
    attention: Attention::UNet {
        widths: &[4, 8, 16],
    },
    ..MICRO
};

/// MICRO without attention ("w/o SA").
pub const MICRO_NO_ATTENTION: ModelConfig = ModelConfig {
    name: "MICRO-NOATT",
    attention: Attention::None,
    ..MICRO
};

/// MICRO with a ResNet encoder of basic blocks ("ResNet").
pub const MICRO_RESNET: ModelConfig = ModelConfig {
    name: "MICRO-RESNET",
    encoder: Encoder::ResNet(ResNetConfig {
        stem_channels: 16,
        stem_kernel: 7,
        stem_stride: 2,
        stem_pool: true,
        stages: &[1, 1, 1],
        widths: &[24, 48, 96],
    }),
    ..MICRO
};

/// PAPER with plain U-Net attention.
pub const PAPER_UNET: ModelConfig = ModelConfig {
    name: "PAPER-UNET",
    attention: Attention::UNet {
        widths: &[8, 16, 32, 64, 128, 256],
    },
    ..PAPER
};

/// PAPER without attention.
pub const PAPER_NO_ATTENTION: ModelConfig = ModelConfig {
    name: "PAPER-NOATT",
    attention: Attention::None,
    ..PAPER
};

/// PAPER with a ResNet-18 encoder.
pub const PAPER_RESNET: ModelConfig = ModelConfig {
    name: "PAPER-RESNET",
    encoder: Encoder::ResNet(ResNetConfig {
        stem_channels: 64,
        stem_kernel: 7,
        stem_stride: 2,
        stem_pool: true,
        stages: &[2, 2, 2, 2],
        widths: &[64, 128, 256, 512],
    }),
    ..PAPER
};

/// Every preset, by name.
pub const PRESETS: &[ModelConfig] = &[
    PAPER,
    MICRO,
    PAPER_UNET,
    PAPER_NO_ATTENTION,
    PAPER_RESNET,
    MICRO_UNET,
    MICRO_NO_ATTENTION,
    MICRO_RESNET,
];

/// The preset called `name` (case-insensitive).
pub fn preset(name: &str) -> Option<ModelConfig> {
    PRESETS
        .iter()
        .find(|c| c.name.eq_ignore_ascii_case(name))
        .copied()
}

#[allow(clippy::indexing_slicing)] // const fn, i < len
const fn all_nonzero_u16(v: &[u16]) -> bool {
    let mut i = 0;
    while i < v.len() {
        if v[i] == 0 {
            return false;
        }
        i += 1;
    }
    true
}

/// Largest canonical encoding of a configuration, bytes.
pub const CONFIG_BYTES_MAX: usize = 256;

/// The canonical byte encoding of a configuration: what the blob stores
/// and the fingerprint hashes. Little-endian, slices length-prefixed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigBytes {
    bytes: [u8; CONFIG_BYTES_MAX],
    len: usize,
}

// const fns over compiled-in configurations; `push` checks its bound.
#[allow(clippy::indexing_slicing)]
impl ConfigBytes {
    /// The encoded bytes.
    pub fn as_bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }

    const fn push(mut self, b: u8) -> Self {
        if self.len < CONFIG_BYTES_MAX {
            self.bytes[self.len] = b;
        }
        // An over-long config sets len past the end: `encode` reports it.
        self.len += 1;
        self
    }

    const fn u16(self, v: u16) -> Self {
        self.push(v as u8).push((v >> 8) as u8)
    }

    const fn u64(mut self, v: u64) -> Self {
        let mut i = 0;
        while i < 8 {
            self = self.push((v >> (8 * i)) as u8);
            i += 1;
        }
        self
    }

    const fn u8s(mut self, v: &[u8]) -> Self {
        self = self.push(v.len() as u8);
        let mut i = 0;
        while i < v.len() {
            self = self.push(v[i]);
            i += 1;
        }
        self
    }

    const fn u16s(mut self, v: &[u16]) -> Self {
        self = self.push(v.len() as u8);
        let mut i = 0;
        while i < v.len() {
            self = self.u16(v[i]);
            i += 1;
        }
        self
    }
}

impl ModelConfig {
    /// The canonical encoding (format tag 1). `None` if it would exceed
    /// [`CONFIG_BYTES_MAX`] (no sensible network does).
    #[allow(clippy::indexing_slicing)] // const fn over compiled-in slices, bounded by len
    pub const fn encode(&self) -> Option<ConfigBytes> {
        let mut e = ConfigBytes {
            bytes: [0; CONFIG_BYTES_MAX],
            len: 0,
        };
        e = e.push(1).u8s(self.name.as_bytes());
        e = e
            .u16(self.input.width)
            .u64(self.input.resolution_m.to_bits());
        e = match self.attention {
            Attention::None => e.push(0),
            Attention::UNet { widths } => e.push(1).u16s(widths),
            Attention::UNetPlusPlus { widths } => e.push(2).u16s(widths),
        };
        e = match self.encoder {
            Encoder::DenseNet(d) => e
                .push(1)
                .u16(d.stem_channels)
                .push(d.stem_kernel)
                .push(d.stem_stride)
                .push(d.stem_pool as u8)
                .u8s(d.blocks)
                .u16(d.growth)
                .u16(d.bottleneck)
                .push(d.compression_percent),
            Encoder::ResNet(r) => e
                .push(2)
                .u16(r.stem_channels)
                .push(r.stem_kernel)
                .push(r.stem_stride)
                .push(r.stem_pool as u8)
                .u8s(r.stages)
                .u16s(r.widths),
        };
        e = e.u16(self.features).u16s(self.head_hidden);
        if e.len > CONFIG_BYTES_MAX {
            None
        } else {
            Some(e)
        }
    }

    /// 64-bit FNV-1a of the canonical encoding: the blob's config fingerprint.
    #[allow(clippy::indexing_slicing)] // const fn, i < len ≤ CONFIG_BYTES_MAX
    pub const fn fingerprint(&self) -> u64 {
        let Some(e) = self.encode() else { return 0 };
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut i = 0;
        while i < e.len && i < e.bytes.len() {
            h ^= e.bytes[i] as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
            i += 1;
        }
        h
    }

    /// Checks what lowering assumes: a valid input grid, attention levels in
    /// `1..=MAX_LEVELS` with non-zero widths and an input divisible by
    /// 2^(levels−1), non-empty encoder stages, non-zero channel counts and
    /// head widths. The presets pass; a custom configuration should be
    /// checked once before use.
    #[allow(clippy::indexing_slicing)] // const fn, i < len
    pub const fn check(&self) -> Result<(), crate::Error> {
        if self.input.check().is_err() || self.features == 0 {
            return Err(crate::Error::InvalidConfig);
        }
        let widths: &[u16] = match self.attention {
            Attention::None => &[],
            Attention::UNet { widths } | Attention::UNetPlusPlus { widths } => {
                if widths.is_empty() || widths.len() > MAX_LEVELS {
                    return Err(crate::Error::InvalidConfig);
                }
                widths
            }
        };
        if !widths.is_empty() && !self.input.width.is_multiple_of(1 << (widths.len() - 1)) {
            return Err(crate::Error::InvalidConfig);
        }
        if !all_nonzero_u16(widths) || !all_nonzero_u16(self.head_hidden) {
            return Err(crate::Error::InvalidConfig);
        }
        let ok = match self.encoder {
            Encoder::DenseNet(d) => {
                d.stem_channels > 0
                    && d.stem_kernel > 0
                    && d.stem_stride > 0
                    && !d.blocks.is_empty()
                    && d.growth > 0
                    && d.compression_percent > 0
                    && d.compression_percent <= 100
            }
            Encoder::ResNet(r) => {
                r.stem_channels > 0
                    && r.stem_kernel > 0
                    && r.stem_stride > 0
                    && !r.stages.is_empty()
                    && r.stages.len() == r.widths.len()
                    && all_nonzero_u16(r.widths)
            }
        };
        if !ok {
            return Err(crate::Error::InvalidConfig);
        }
        Ok(())
    }

    /// The configuration with another attention module (for ablations).
    pub const fn with_attention(mut self, attention: Attention) -> Self {
        self.attention = attention;
        self
    }

    /// The configuration with another encoder (for ablations).
    pub const fn with_encoder(mut self, encoder: Encoder) -> Self {
        self.encoder = encoder;
        self
    }
}
