//! Saving and loading learners: modules and optimisers in burn's own burnpack format, the rest in JSON.
//!
//! A checkpoint is a directory: `meta.json` (learner kind, shapes, configuration, normalisers, counters, RNG state)
//! and one burnpack file per module and optimiser. It is written to a temporary sibling directory and renamed into
//! place, so an interrupted save leaves the previous checkpoint intact.

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::ModuleOptimizer;
use burn::store::{BurnpackStore, ModuleSnapshot};
use burn::tensor::Tensor;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{AgentError, AgentShapes, Normalizer};

/// The JSON part of a checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Meta {
    pub format: u32,
    pub kind: String,
    pub shapes: AgentShapes,
    pub config: serde_json::Value,
    pub observation_normalizer: Normalizer,
    pub goal_normalizer: Normalizer,
    pub updates: u64,
    pub rng: RngState,
}

pub(crate) const FORMAT: u32 = 1;

/// The position of a ChaCha stream, enough to continue it exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct RngState {
    seed: [u8; 32],
    stream: u64,
    word_pos: String,
}

impl RngState {
    pub fn capture(rng: &ChaCha8Rng) -> Self {
        Self { seed: rng.get_seed(), stream: rng.get_stream(), word_pos: rng.get_word_pos().to_string() }
    }

    pub fn restore(&self, path: &Path) -> Result<ChaCha8Rng, AgentError> {
        use rand::SeedableRng;
        let word_pos: u128 = self.word_pos.parse().map_err(|_| corrupt(path, "bad RNG position"))?;
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(word_pos);
        Ok(rng)
    }
}

pub(crate) fn corrupt(path: &Path, reason: impl Into<String>) -> AgentError {
    AgentError::Checkpoint { path: path.display().to_string(), reason: reason.into() }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> AgentError + '_ {
    move |source| AgentError::Io { path: path.display().to_string(), source }
}

/// A checkpoint being written into a temporary directory.
pub(crate) struct Writer {
    target: PathBuf,
    temporary: PathBuf,
}

/// The first NaN or infinity among the float parameters of `module`, if any.
fn first_non_finite<M: Module>(module: &M) -> Option<f32> {
    struct Scan(Option<f32>);
    impl ModuleVisitor for Scan {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if self.0.is_none() {
                let values = param.val().into_data();
                let values = values.as_slice::<f32>().unwrap_or(&[]);
                self.0 = values.iter().copied().find(|v| !v.is_finite());
            }
        }
    }
    let mut scan = Scan(None);
    module.visit(&mut scan);
    scan.0
}

impl Writer {
    pub fn new(target: &Path) -> Result<Self, AgentError> {
        let name = target.file_name().map_or_else(|| "checkpoint".into(), |n| n.to_string_lossy().into_owned());
        let temporary = target.with_file_name(format!(".{name}.partial-{}", std::process::id()));
        if temporary.exists() {
            fs::remove_dir_all(&temporary).map_err(io(&temporary))?;
        }
        fs::create_dir_all(&temporary).map_err(io(&temporary))?;
        Ok(Self { target: target.to_path_buf(), temporary })
    }

    /// Saves `module` as `name.bpk`, refusing one with a non-finite weight (every resume from it would diverge).
    pub fn module<M: Module>(&self, name: &str, module: &M) -> Result<(), AgentError> {
        if let Some(value) = first_non_finite(module) {
            return Err(AgentError::NonFiniteWeights { module: name.to_string(), value });
        }
        let path = self.temporary.join(format!("{name}.bpk"));
        let mut store = BurnpackStore::from_file(&path).overwrite(true).auto_extension(false);
        module.save_into(&mut store).map_err(|e| corrupt(&path, format!("saving module `{name}`: {e}")))
    }

    pub fn optimizer(&self, name: &str, optimizer: &ModuleOptimizer) -> Result<(), AgentError> {
        let path = self.temporary.join(format!("{name}.optim.bpk"));
        optimizer.save(&path).map_err(|e| corrupt(&path, format!("saving optimiser `{name}`: {e:?}")))
    }

    pub fn finish(self, meta: &Meta) -> Result<(), AgentError> {
        let path = self.temporary.join("meta.json");
        let text = serde_json::to_string_pretty(meta).map_err(|e| corrupt(&path, e.to_string()))?;
        fs::write(&path, text).map_err(io(&path))?;
        let old = self.target.with_file_name(format!(
            ".{}.old-{}",
            self.target.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            std::process::id()
        ));
        if self.target.exists() {
            fs::rename(&self.target, &old).map_err(io(&self.target))?;
        }
        fs::rename(&self.temporary, &self.target).map_err(io(&self.target))?;
        if old.exists() {
            fs::remove_dir_all(&old).map_err(io(&old))?;
        }
        Ok(())
    }
}

/// The JSON header of a learner's checkpoint.
pub(crate) fn meta<C: Serialize>(
    dir: &Path,
    kind: &str,
    shapes: AgentShapes,
    config: &C,
    stage: &crate::inputs::InputStage,
    updates: u64,
    rng: &ChaCha8Rng,
) -> Result<Meta, AgentError> {
    Ok(Meta {
        format: FORMAT,
        kind: kind.into(),
        shapes,
        config: serde_json::to_value(config).map_err(|e| corrupt(dir, e.to_string()))?,
        observation_normalizer: stage.observation.clone(),
        goal_normalizer: stage.goal.clone(),
        updates,
        rng: RngState::capture(rng),
    })
}

/// Reads `meta.json`, checks kind, shapes and configuration against the learner's, and restores the RNG.
pub(crate) fn read_checked<C: serde::de::DeserializeOwned + PartialEq>(
    dir: &Path,
    kind: &str,
    shapes: &AgentShapes,
    config: &C,
) -> Result<(Meta, ChaCha8Rng), AgentError> {
    let meta = read_meta(dir, kind, shapes)?;
    let saved: C = serde_json::from_value(meta.config.clone())
        .map_err(|e| corrupt(dir, format!("configuration unreadable: {e}")))?;
    if saved != *config {
        return Err(corrupt(dir, "was saved with another configuration"));
    }
    let rng = meta.rng.restore(dir)?;
    Ok((meta, rng))
}

/// Reads `meta.json` and checks the learner kind and shapes.
pub(crate) fn read_meta(dir: &Path, kind: &str, shapes: &AgentShapes) -> Result<Meta, AgentError> {
    let path = dir.join("meta.json");
    let text = fs::read_to_string(&path).map_err(|e| corrupt(&path, format!("cannot read: {e}")))?;
    let meta: Meta = serde_json::from_str(&text).map_err(|e| corrupt(&path, format!("malformed: {e}")))?;
    if meta.format != FORMAT {
        return Err(corrupt(&path, format!("format {} is not the supported {FORMAT}", meta.format)));
    }
    if meta.kind != kind {
        return Err(corrupt(dir, format!("holds a `{}` learner, not `{kind}`", meta.kind)));
    }
    if meta.shapes != *shapes {
        return Err(corrupt(
            dir,
            format!("was saved for shapes {:?}, this learner has {:?} (another task?)", meta.shapes, shapes),
        ));
    }
    if meta.observation_normalizer.dim() != shapes.observation_dim || meta.goal_normalizer.dim() != shapes.goal_dim {
        return Err(corrupt(&path, "normaliser sizes do not match the shapes"));
    }
    Ok(meta)
}

/// Loads a module's weights from `dir/name.bpk` into `module`, requiring every tensor to match.
pub(crate) fn load_module<M: Module>(dir: &Path, name: &str, module: &mut M) -> Result<(), AgentError> {
    let path = dir.join(format!("{name}.bpk"));
    if !path.exists() {
        return Err(corrupt(&path, "missing"));
    }
    let mut store = BurnpackStore::from_file(&path).auto_extension(false).allow_partial(false).validate(true);
    let result = module.load_from(&mut store).map_err(|e| corrupt(&path, format!("unreadable: {e}")))?;
    if !result.errors.is_empty() || !result.missing.is_empty() {
        return Err(corrupt(
            &path,
            format!("does not fit the module: {} errors, {} missing", result.errors.len(), result.missing.len()),
        ));
    }
    Ok(())
}

/// Loads an optimiser's state from `dir/name.optim.bpk`.
pub(crate) fn load_optimizer(dir: &Path, name: &str, optimizer: &mut ModuleOptimizer) -> Result<(), AgentError> {
    let path = dir.join(format!("{name}.optim.bpk"));
    if !path.exists() {
        return Err(corrupt(&path, "missing"));
    }
    let loaded = optimizer.clone().load(&path).map_err(|e| corrupt(&path, format!("unreadable: {e:?}")))?;
    *optimizer = loaded;
    Ok(())
}

#[cfg(test)]
mod tests {
    use burn::module::{Module, ModuleMapper, Param};
    use burn::tensor::Tensor;
    use rand::SeedableRng;

    use super::*;
    use crate::MlpConfig;

    #[test]
    fn a_module_with_a_non_finite_weight_is_refused_and_nothing_is_written() {
        let device = crate::device("flex").unwrap();
        let config = MlpConfig { input: 3, hidden: vec![4], output: 2, output_gain: 1.0 };
        let mlp = config.init(&device, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(first_non_finite(&mlp), None);
        struct Poison;
        impl ModuleMapper for Poison {
            fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
                param.map(|t| t.div_scalar(0.0))
            }
        }
        let poisoned = mlp.map(&mut Poison);
        assert!(first_non_finite(&poisoned).is_some_and(|v| !v.is_finite()));
        let root = tempfile::tempdir().unwrap();
        let writer = Writer::new(&root.path().join("learner")).unwrap();
        let err = writer.module("actor", &poisoned).unwrap_err();
        assert!(matches!(&err, AgentError::NonFiniteWeights { module, .. } if module == "actor"), "{err}");
        assert!(!writer.temporary.join("actor.bpk").exists());
        writer.module("actor", &config.init(&device, &mut ChaCha8Rng::seed_from_u64(1))).unwrap();
    }
}
