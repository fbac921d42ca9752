//! A user's own exploration strategy as a value, as an [`Agent`](crate::Agent) is a learner: a name, a typed
//! configuration table `[name]` in the run's `config.toml`, and a factory of the strategy
//! ([`cairn_explore::Exploration`]) from that table. An agent explores with one through
//! [`Agent::with_own_exploration`](crate::Agent::with_own_exploration); without one it explores with the shipped
//! explorer of the `[exploration]` section.

use std::fmt;
use std::sync::Arc;

use cairn_env::EnvSpec;
use cairn_explore::Exploration;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::TrainError;

/// An exploration strategy's configuration table: every key with a default (`#[serde(default,
/// deny_unknown_fields)]`, so a misspelt key is an error naming it) and a range check.
pub trait ExplorationTable: Serialize + DeserializeOwned + Default + Send + Sync + 'static {
    /// Checks every value's range, naming the key (`last-test-epsilon.floor`).
    ///
    /// # Errors
    /// A value out of range.
    fn validate(&self) -> Result<(), TrainError> {
        Ok(())
    }
}

/// What an exploration strategy is made from.
#[derive(Debug, Clone, Copy)]
pub struct ExplorationInputs<'a> {
    /// The env's spaces and episode length.
    pub spec: &'a EnvSpec,
    /// The number of subtasks (the decomposition's subgoals; 1 without demonstrations).
    pub subtasks: usize,
    /// Whether the run's variant adapts exploration to test success (`ad` / `adae`: `exploration.adaptive`).
    pub adaptive: bool,
}

type Make = dyn Fn(&toml::Table, &ExplorationInputs<'_>) -> Result<Box<dyn Exploration>, TrainError> + Send + Sync;
type Check = dyn Fn(&toml::Table) -> Result<(), TrainError> + Send + Sync;

/// An exploration strategy Cairn does not ship, as a value: its name (its table's), its configuration's defaults
/// and its factory.
#[derive(Clone)]
pub struct OwnExploration {
    name: String,
    defaults: toml::Table,
    check: Arc<Check>,
    make: Arc<Make>,
}

impl fmt::Debug for OwnExploration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("OwnExploration").field("name", &self.name).finish_non_exhaustive()
    }
}

fn parse<C: ExplorationTable>(name: &str, table: &toml::Table) -> Result<C, TrainError> {
    toml::Value::Table(table.clone()).try_into().map_err(|e| TrainError::malformed(format!("[{name}]"), e))
}

impl OwnExploration {
    /// A strategy named `name`, configured by the run's table `[name]` (with `C::default()` for keys the run does
    /// not set), made by `make`.
    ///
    /// # Errors
    /// [`TrainError::InvalidTableName`] for a name that is not lowercase words joined by dashes, or that is one
    /// of the configuration's own sections or a shipped algorithm's.
    pub fn new<C, F>(name: &str, make: F) -> Result<Self, TrainError>
    where
        C: ExplorationTable,
        F: Fn(C, &ExplorationInputs<'_>) -> Result<Box<dyn Exploration>, TrainError> + Send + Sync + 'static,
    {
        check_name(name)?;
        let defaults =
            toml::Table::try_from(C::default()).map_err(|e| TrainError::malformed(format!("[{name}]"), e))?;
        let (checked, made) = (name.to_string(), name.to_string());
        Ok(Self {
            name: name.to_string(),
            defaults,
            check: Arc::new(move |table| parse::<C>(&checked, table)?.validate()),
            make: Arc::new(move |table, inputs| make(parse::<C>(&made, table)?, inputs)),
        })
    }

    /// The strategy's name: its table in `config.toml`.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its configuration table with every key at its default.
    #[must_use]
    pub fn defaults(&self) -> &toml::Table {
        &self.defaults
    }

    /// Checks a configuration table of this strategy: unknown keys and values out of range, named.
    ///
    /// # Errors
    /// [`TrainError::OutOfRange`] or [`TrainError::Malformed`] naming the key.
    pub fn validate(&self, table: &toml::Table) -> Result<(), TrainError> {
        (self.check)(table)
    }

    /// The strategy of configuration `table` for a run of `inputs`.
    ///
    /// # Errors
    /// A table that does not parse, or what the factory refuses.
    pub fn exploration(
        &self,
        table: &toml::Table,
        inputs: &ExplorationInputs<'_>,
    ) -> Result<Box<dyn Exploration>, TrainError> {
        (self.make)(table, inputs)
    }
}

fn check_name(name: &str) -> Result<(), TrainError> {
    let invalid = |why: &str| Err(TrainError::InvalidTableName { name: name.to_string(), why: why.to_string() });
    if !crate::algo::is_table_name(name) {
        return invalid("lowercase letters and digits, words joined by single dashes, at most 64 characters");
    }
    if crate::algo::SECTIONS.contains(&name) {
        return invalid("it is a section of every configuration");
    }
    if crate::algo::Algo::SHIPPED.iter().any(|algo| algo.name() == name) {
        return invalid("it is a shipped algorithm's table");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use cairn_explore::ExplorationConfig;
    use serde::Deserialize;

    use super::*;

    #[derive(Debug, Default, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Fixed {
        epsilon: f32,
    }

    impl ExplorationTable for Fixed {
        fn validate(&self) -> Result<(), TrainError> {
            if (0.0..=1.0).contains(&self.epsilon) {
                Ok(())
            } else {
                Err(TrainError::out_of_range("fixed.epsilon", self.epsilon.to_string(), "0 to 1"))
            }
        }
    }

    fn fixed(name: &str) -> Result<OwnExploration, TrainError> {
        OwnExploration::new(name, |c: Fixed, inputs| {
            let config = ExplorationConfig { epsilon: c.epsilon, ..ExplorationConfig::default() };
            Ok(Box::new(config.init(inputs.subtasks).map_err(|e| TrainError::malformed("[fixed]", e))?))
        })
    }

    #[test]
    fn a_table_is_checked_with_its_keys_named_and_names_that_would_collide_are_refused() {
        let own = fixed("fixed").unwrap();
        assert_eq!(own.defaults()["epsilon"].as_float(), Some(0.0));
        let table = |text: &str| text.parse::<toml::Table>().unwrap();
        own.validate(&table("epsilon = 0.5")).unwrap();
        assert!(own.validate(&table("epsilon = 2.0")).unwrap_err().to_string().contains("`fixed.epsilon` = 2"));
        let unknown = own.validate(&table("epsilom = 0.5")).unwrap_err().to_string();
        assert!(unknown.contains("[fixed]") && unknown.contains("epsilom"), "{unknown}");
        for (name, why) in [("Fixed", "lowercase"), ("exploration", "section"), ("sac", "shipped"), ("a--b", "dashes")]
        {
            let err = fixed(name).unwrap_err().to_string();
            assert!(err.contains(why) && err.contains(&format!("`{name}`")), "{name}: {err}");
        }
    }
}
