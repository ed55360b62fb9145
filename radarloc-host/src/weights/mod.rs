//! Float weights: a name → f32 tensor map, safetensors I/O and seeded
//! He initialisation; [`names`] is the tensor-naming contract (training
//! writes these names).

use std::collections::BTreeMap;
use std::path::Path;

use radarloc_core::model::{Encoder, ModelConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub mod names;

use crate::error::ModelError;
use crate::graph::host_graph;
use names::{all_tensors, TRANSLATION_MEAN, TRANSLATION_STD};

/// One f32 tensor.
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor {
    /// Dimensions, PyTorch order.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub data: Vec<f32>,
}

/// Float weights by documented name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Weights {
    tensors: BTreeMap<String, Tensor>,
    /// The configuration the weights are for (safetensors metadata `config`).
    pub config: Option<String>,
}

impl Weights {
    /// Adds or replaces a tensor.
    pub fn insert(&mut self, name: impl Into<String>, shape: Vec<usize>, data: Vec<f32>) {
        self.tensors.insert(name.into(), Tensor { shape, data });
    }

    /// The tensor `name`.
    pub fn get(&self, name: &str) -> Option<&Tensor> {
        self.tensors.get(name)
    }

    /// The tensor `name`, to change in place.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut Tensor> {
        self.tensors.get_mut(name)
    }

    /// The tensor `name`, which must have `shape`.
    pub fn expect(&self, name: &str, shape: &[usize]) -> Result<&Tensor, ModelError> {
        let t = self
            .get(name)
            .ok_or_else(|| ModelError::MissingTensor { name: name.into() })?;
        if t.shape != shape {
            return Err(ModelError::TensorShape {
                name: name.into(),
                expected: shape.to_vec(),
                found: t.shape.clone(),
            });
        }
        Ok(t)
    }

    /// Names in sorted order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.tensors.keys().map(String::as_str)
    }

    /// Checks that every tensor `cfg` needs is present with its shape.
    pub fn check(&self, cfg: &ModelConfig) -> Result<(), ModelError> {
        let g = host_graph(cfg);
        let resnet = matches!(cfg.encoder, Encoder::ResNet(_));
        for (name, shape) in all_tensors(g.ops(), resnet) {
            self.expect(&name, &shape)?;
        }
        Ok(())
    }

    /// Translation normalization (mean, std).
    pub fn normalization(&self) -> ([f32; 3], [f32; 3]) {
        let three = |name: &str, default: f32| -> [f32; 3] {
            self.get(name)
                .and_then(|t| <[f32; 3]>::try_from(t.data.as_slice()).ok())
                .unwrap_or([default; 3])
        };
        (three(TRANSLATION_MEAN, 0.0), three(TRANSLATION_STD, 1.0))
    }

    /// Writes a safetensors file (f32 LE).
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let bytes: Vec<(String, Vec<u8>, Vec<usize>)> = self
            .tensors
            .iter()
            .map(|(n, t)| {
                (
                    n.clone(),
                    t.data.iter().flat_map(|v| v.to_le_bytes()).collect(),
                    t.shape.clone(),
                )
            })
            .collect();
        let views: Vec<(String, safetensors::tensor::TensorView<'_>)> = bytes
            .iter()
            .map(|(n, b, s)| {
                safetensors::tensor::TensorView::new(safetensors::Dtype::F32, s.clone(), b)
                    .map(|v| (n.clone(), v))
                    .map_err(|e| safetensors_error(path, e))
            })
            .collect::<Result<_, _>>()?;
        let metadata = self
            .config
            .as_ref()
            .map(|c| [("config".to_string(), c.clone())].into_iter().collect());
        safetensors::serialize_to_file(views, metadata, path)
            .map_err(|e| safetensors_error(path, e))
    }

    /// Reads a safetensors file; every tensor must be f32.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let bytes = std::fs::read(path).map_err(|source| ModelError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let st = safetensors::SafeTensors::deserialize(&bytes)
            .map_err(|e| safetensors_error(path, e))?;
        let mut w = Self::default();
        if let Ok((_, meta)) = safetensors::SafeTensors::read_metadata(&bytes) {
            w.config = meta
                .metadata()
                .as_ref()
                .and_then(|m| m.get("config").cloned());
        }
        for (name, view) in st.tensors() {
            if view.dtype() != safetensors::Dtype::F32 {
                return Err(ModelError::Safetensors {
                    path: path.display().to_string(),
                    message: format!("tensor {name:?} is {:?}, expected F32", view.dtype()),
                });
            }
            let data = view
                .data()
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            w.insert(name, view.shape().to_vec(), data);
        }
        Ok(w)
    }

    /// Seeded random weights for `cfg`: He-normal convolutions and linear
    /// layers (fan-in), small biases, and BatchNorm statistics that are not
    /// the identity (γ ∈ [0.5, 1.5], β ~ N(0, 0.1), mean ~ N(0, 0.1),
    /// var ∈ [0.5, 2]). The translation normalization is mean 0, std 1.
    pub fn init(cfg: &ModelConfig, seed: u64) -> Self {
        let g = host_graph(cfg);
        let resnet = matches!(cfg.encoder, Encoder::ResNet(_));
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut w = Self {
            config: Some(cfg.name.to_string()),
            ..Self::default()
        };
        let normal = |rng: &mut ChaCha8Rng, std: f32, n: usize| -> Vec<f32> {
            let d = Normal::new(0.0f32, std)
                .unwrap_or_else(|_| unreachable!("std {std} is finite and positive"));
            (0..n).map(|_| d.sample(rng)).collect()
        };
        for (name, shape) in all_tensors(g.ops(), resnet) {
            let n: usize = shape.iter().product();
            let data = if name.ends_with(".running_var") {
                (0..n).map(|_| rng.random_range(0.5..2.0)).collect()
            } else if name.ends_with(".running_mean") {
                normal(&mut rng, 0.1, n)
            } else if is_bn(&name, ".weight") {
                (0..n).map(|_| rng.random_range(0.5..1.5)).collect()
            } else if is_bn(&name, ".bias") || name.ends_with(".bias") {
                normal(&mut rng, 0.05, n)
            } else if name == TRANSLATION_MEAN {
                vec![0.0; 3]
            } else if name == TRANSLATION_STD {
                vec![1.0; 3]
            } else {
                let fan_in: usize = shape.iter().skip(1).product();
                normal(&mut rng, (2.0 / fan_in.max(1) as f32).sqrt(), n)
            };
            w.insert(name, shape, data);
        }
        w
    }
}

/// Whether `name` is a BatchNorm tensor ending in `field`.
fn is_bn(name: &str, field: &str) -> bool {
    name.strip_suffix(field).is_some_and(|m| {
        let last = m.rsplit('.').next().unwrap_or("");
        last.starts_with("norm") || last.starts_with("bn") || last == "bn"
    })
}

fn safetensors_error(path: &Path, e: impl std::fmt::Display) -> ModelError {
    ModelError::Safetensors {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}
